// json_arrays.h: writes a JSON object of numeric arrays (a frame's particles and contacts) as
// text, without building an nlohmann::json first (one allocation per number): each double is
// written by std::to_chars as the shortest text that reads back to the same value (round trip
// exact, locale independent), a non-finite one as null, as nlohmann's dump does.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace api {

class JsonArrays {
 public:
  JsonArrays() { text_ = "{"; }
  JsonArrays& add(const char* name, const std::vector<double>& v);
  JsonArrays& add(const char* name, const std::vector<uint32_t>& v);
  JsonArrays& add(const char* name, const std::vector<int32_t>& v);
  JsonArrays& add(const char* name, const std::vector<uint8_t>& v);  // as 0 / 1 integers
  JsonArrays& add(const char* name, double v);
  // the finished object
  std::string str() const { return text_ + "}"; }

 private:
  void key(const char* name);
  // the array v as numbers of type T (defined in json_arrays.cc, where the overloads use it)
  template <class T, class C>
  JsonArrays& add_as(const char* name, const std::vector<C>& v);
  std::string text_;
};

// Appends one number as JsonArrays writes it (shortest round-trip text; null when non-finite).
void append_json_number(std::string& out, double v);

// A table as the JSON object {"columns": [names], "rows": [[row], ...], "units": [units]} (the key
// order of nlohmann's dump), for a table that grows by rows and is written again and again (a
// run's series at every frame): each row is rendered once, when text() first sees it.
class JsonTable {
 public:
  JsonTable(std::vector<std::string> names, std::vector<std::string> units);
  // cols[k][r]: column k, row r; every column as long as the first. The rows rendered before
  // are reused, so cols must have grown by rows since the last call (columns that became
  // shorter are rendered again from the start; rows changed in place are not seen)
  std::string text(const std::vector<std::vector<double>>& cols);

 private:
  std::string head_, tail_, rows_;
  std::size_t rendered_ = 0;
};

}  // namespace api
