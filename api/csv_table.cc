// csv_table.cc: see csv_table.h.
#include "api/csv_table.h"

namespace api {

std::vector<std::map<std::string, std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> lines(1);
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      lines.back().push_back(field), field.clear();
    } else if (c == '\n') {
      lines.back().push_back(field), field.clear();
      lines.emplace_back();
    } else if (c != '\r') {
      field += c;
    }
  }
  if (!field.empty() || !lines.back().empty()) lines.back().push_back(field);
  std::vector<std::map<std::string, std::string>> out;
  for (std::size_t r = 1; r < lines.size(); ++r) {
    if (lines[r].size() < 2) continue;
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < lines[0].size() && k < lines[r].size(); ++k) row[lines[0][k]] = lines[r][k];
    out.push_back(std::move(row));
  }
  return out;
}

}  // namespace api
