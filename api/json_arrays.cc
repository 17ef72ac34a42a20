// json_arrays.cc: see json_arrays.h.
#include "api/json_arrays.h"

#include <charconv>
#include <cmath>
#include <type_traits>

namespace api {
namespace {

template <class T>
void append_number(std::string& out, T v) {
  char buf[32];
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(v)) {
      out += "null";
      return;
    }
    if (v == 0 && std::signbit(v)) {  // "-0" would read back as the integer 0
      out += "-0.0";
      return;
    }
  }
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

template <class T, class C>
void append_array(std::string& out, const std::vector<C>& v) {
  out.reserve(out.size() + 2 + 24 * v.size());
  out += '[';
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (k) out += ',';
    append_number(out, static_cast<T>(v[k]));
  }
  out += ']';
}

std::string string_array(const std::vector<std::string>& v) {
  std::string out = "[";
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (k) out += ',';
    out += '"';
    out += v[k];  // column names and units are fixed identifiers: nothing to escape
    out += '"';
  }
  return out + "]";
}

}  // namespace

void append_json_number(std::string& out, double v) { append_number(out, v); }

JsonTable::JsonTable(std::vector<std::string> names, std::vector<std::string> units)
    : head_("{\"columns\":" + string_array(names) + ",\"rows\":["),
      tail_("],\"units\":" + string_array(units) + "}") {}

std::string JsonTable::text(const std::vector<std::vector<double>>& cols) {
  const std::size_t n = cols.empty() ? 0 : cols[0].size();
  if (n < rendered_) {  // the columns were replaced by shorter ones (not just grown): start again
    rows_.clear();
    rendered_ = 0;
  }
  for (; rendered_ < n; ++rendered_) {
    if (rendered_) rows_ += ',';
    rows_ += '[';
    for (std::size_t k = 0; k < cols.size(); ++k) {
      if (k) rows_ += ',';
      append_number(rows_, cols[k][rendered_]);
    }
    rows_ += ']';
  }
  return head_ + rows_ + tail_;
}

void JsonArrays::key(const char* name) {
  if (text_.size() > 1) text_ += ',';
  text_ += '"';
  text_ += name;  // names are fixed identifiers: nothing to escape
  text_ += "\":";
}

template <class T, class C>
JsonArrays& JsonArrays::add_as(const char* name, const std::vector<C>& v) {
  key(name);
  append_array<T>(text_, v);
  return *this;
}

JsonArrays& JsonArrays::add(const char* name, const std::vector<double>& v) { return add_as<double>(name, v); }
JsonArrays& JsonArrays::add(const char* name, const std::vector<uint32_t>& v) { return add_as<uint32_t>(name, v); }
JsonArrays& JsonArrays::add(const char* name, const std::vector<int32_t>& v) { return add_as<int32_t>(name, v); }
JsonArrays& JsonArrays::add(const char* name, const std::vector<uint8_t>& v) { return add_as<int>(name, v); }

JsonArrays& JsonArrays::add(const char* name, double v) {
  key(name);
  append_number(text_, v);
  return *this;
}

}  // namespace api
