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

}  // namespace

void JsonArrays::key(const char* name) {
  if (text_.size() > 1) text_ += ',';
  text_ += '"';
  text_ += name;  // names are fixed identifiers: nothing to escape
  text_ += "\":";
}

JsonArrays& JsonArrays::add(const char* name, const std::vector<double>& v) {
  key(name);
  append_array<double>(text_, v);
  return *this;
}

JsonArrays& JsonArrays::add(const char* name, const std::vector<uint32_t>& v) {
  key(name);
  append_array<uint32_t>(text_, v);
  return *this;
}

JsonArrays& JsonArrays::add(const char* name, const std::vector<int32_t>& v) {
  key(name);
  append_array<int32_t>(text_, v);
  return *this;
}

JsonArrays& JsonArrays::add(const char* name, const std::vector<uint8_t>& v) {
  key(name);
  append_array<int>(text_, v);
  return *this;
}

JsonArrays& JsonArrays::add(const char* name, double v) {
  key(name);
  append_number(text_, v);
  return *this;
}

}  // namespace api
