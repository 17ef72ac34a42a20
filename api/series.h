// series.h: the series a run records, column-major: the scene's own columns (its driver's),
// then the columns every scene has.
#pragma once
#include <string>
#include <vector>

#include "api/json_arrays.h"
#include "api/scene_driver.h"

namespace api {

struct Series {
  // the columns every scene records after its own: contacts, contacts in the scene's region,
  // kinetic energy [J], unbalanced-force ratio, time step [s], step, simulated time [s], and
  // the wall time over all attempts [s]
  static std::vector<Column> common_columns();

  explicit Series(const std::vector<Column>& scene_columns);

  std::vector<std::string> names, units;
  std::vector<std::vector<double>> cols;

  // Appends one row (one value per column; non-finite values written as 0).
  void add(const std::vector<double>& row);
  // The column named `name`, or null.
  const std::vector<double>* column(const std::string& name) const;
  // series.json, {"columns", "rows", "units"}: written at every frame, so each row is rendered
  // once (api::JsonTable)
  std::string to_text() { return table.text(cols); }

 private:
  JsonTable table;
};

}  // namespace api
