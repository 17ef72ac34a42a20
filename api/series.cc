// series.cc: see series.h.
#include "api/series.h"

#include "api/run_support.h"

namespace api {
namespace {

std::vector<Column> all_columns(const std::vector<Column>& scene) {
  std::vector<Column> c = scene;
  for (const Column& k : Series::common_columns()) c.push_back(k);
  return c;
}

std::vector<std::string> names_of(const std::vector<Column>& c) {
  std::vector<std::string> v;
  for (const Column& k : c) v.push_back(k.name);
  return v;
}

std::vector<std::string> units_of(const std::vector<Column>& c) {
  std::vector<std::string> v;
  for (const Column& k : c) v.push_back(k.units);
  return v;
}

}  // namespace

std::vector<Column> Series::common_columns() {
  return {{"contacts", "-"}, {"contacts_region", "-"}, {"kinetic_energy", "J"},
          {"unbalanced", "-"}, {"dt", "s"}, {"step", "-"}, {"time", "s"}, {"wall_time", "s"}};
}

Series::Series(const std::vector<Column>& scene_columns)
    : names(names_of(all_columns(scene_columns))),
      units(units_of(all_columns(scene_columns))),
      cols(names.size()),
      table(names, units) {}

void Series::add(const std::vector<double>& row) {
  for (std::size_t k = 0; k < cols.size(); ++k) cols[k].push_back(fin(row[k]));
}

const std::vector<double>* Series::column(const std::string& name) const {
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return &cols[k];
  return nullptr;
}

}  // namespace api
