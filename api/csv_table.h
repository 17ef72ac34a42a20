// csv_table.h: the rows of a small CSV table (RFC 4180 quoting) as name -> value maps, for the
// published benchmark tables that the build embeds (api/accuracy_tables.h).
#pragma once
#include <map>
#include <string>
#include <vector>

namespace api {

// One map per data row, keyed by the header row's names; rows of fewer than two fields (a
// trailing newline) are left out.
std::vector<std::map<std::string, std::string>> csv_rows(const std::string& text);

}  // namespace api
