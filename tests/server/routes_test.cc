// The route table (Api::routes) against docs/api.md's "Routes" table: every route is
// documented, and every documented route exists.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "server/http_api.h"

namespace {

// "METHOD /path" of each row of the "## Routes" table, the query part ("?..." or "[?...]") cut.
std::set<std::string> documented_routes() {
  std::ifstream in(std::string(DEMD_SOURCE_DIR) + "/docs/api.md");
  std::set<std::string> out;
  std::string line;
  bool in_section = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) {
      in_section = line == "## Routes";
      continue;
    }
    if (!in_section || line.rfind("| `", 0) != 0) continue;
    const size_t open = 3, close = line.find('`', open);
    if (close == std::string::npos) continue;
    std::string route = line.substr(open, close - open);
    route = route.substr(0, route.find_first_of("?["));
    out.insert(route);
  }
  return out;
}

std::set<std::string> table_routes() {
  std::set<std::string> out;
  for (const auto& r : server::Api::routes()) out.insert(std::string(r.method) + " " + r.pattern);
  return out;
}

}  // namespace

TEST(Routes, EveryRouteIsDocumented) {
  const std::set<std::string> docs = documented_routes();
  ASSERT_FALSE(docs.empty()) << "no \"## Routes\" table in docs/api.md";
  for (const std::string& r : table_routes()) {
    EXPECT_TRUE(docs.count(r)) << r << " is missing from docs/api.md's Routes table";
  }
}

TEST(Routes, EveryDocumentedRouteExists) {
  const std::set<std::string> table = table_routes();
  for (const std::string& r : documented_routes()) {
    EXPECT_TRUE(table.count(r)) << "docs/api.md lists " << r << ", which Api::routes() lacks";
  }
}

TEST(Routes, OneRowPerMethodAndPath) {
  EXPECT_EQ(table_routes().size(), server::Api::routes().size());
}
