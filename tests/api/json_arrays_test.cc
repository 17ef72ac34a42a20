// Tests of api/json_arrays: the text is JSON that reads back to exactly the values written, and
// to the same document as nlohmann's own dump of the same arrays.
#include "api/json_arrays.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using nlohmann::json;

TEST(JsonArrays, ReadsBackBitwiseAndMatchesNlohmann) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> x;
  for (int k = 0; k < 2000; ++k) x.push_back(u(rng) * std::pow(10.0, (k % 40) - 20));
  x.push_back(0.0);
  x.push_back(-0.0);
  x.push_back(std::numeric_limits<double>::denorm_min());
  x.push_back(std::numeric_limits<double>::max());
  x.push_back(0.1);
  const std::vector<uint32_t> id = {0, 1, 4294967295u};
  const std::vector<int32_t> chain = {-1, 0, 2147483647};
  const std::vector<uint8_t> strong = {0, 1, 1};
  api::JsonArrays w;
  w.add("x", x).add("id", id).add("chain_id", chain).add("strong", strong).add("mean", 2.5);
  const json back = json::parse(w.str());
  const json ref = {{"x", x}, {"id", id}, {"chain_id", chain}, {"strong", strong}, {"mean", 2.5}};
  EXPECT_EQ(back, ref);
  const std::vector<double> xb = back["x"].get<std::vector<double>>();
  ASSERT_EQ(xb.size(), x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    EXPECT_EQ(std::signbit(xb[k]), std::signbit(x[k])) << k;
    EXPECT_EQ(xb[k], x[k]) << k;  // round trip exact
  }
}

TEST(JsonArrays, NonFiniteIsNullAndEmptyArraysAndObjectsAreValid) {
  api::JsonArrays w;
  EXPECT_EQ(json::parse(w.str()), json::object());
  const std::vector<double> v = {1.0, std::nan(""), std::numeric_limits<double>::infinity(), -2.0};
  w.add("v", v).add("empty", std::vector<double>{}).add("bad", std::nan(""));
  const json back = json::parse(w.str());
  ASSERT_EQ(back["v"].size(), 4u);
  EXPECT_EQ(back["v"][0], 1.0);
  EXPECT_TRUE(back["v"][1].is_null());
  EXPECT_TRUE(back["v"][2].is_null());
  EXPECT_EQ(back["v"][3], -2.0);
  EXPECT_TRUE(back["empty"].is_array());
  EXPECT_TRUE(back["empty"].empty());
  EXPECT_TRUE(back["bad"].is_null());
  // the same as nlohmann's dump of non-finite numbers
  EXPECT_EQ(back, json::parse(json({{"v", v}, {"empty", json::array()}, {"bad", std::nan("")}}).dump()));
}

TEST(JsonTable, GrowsByRowsAndReadsBackAsTheWholeTable) {
  // a table written again after rows were added (a run's series at every frame) holds every
  // row exactly once, in order, with values that read back exactly, like nlohmann's dump of the
  // whole table
  const std::vector<std::string> names = {"u_over_h", "K", "step"}, units = {"-", "-", "-"};
  api::JsonTable t(names, units);
  std::vector<std::vector<double>> cols(3);
  auto expected = [&] {
    json rows = json::array();
    for (std::size_t r = 0; r < cols[0].size(); ++r) rows.push_back({cols[0][r], cols[1][r], cols[2][r]});
    return json{{"columns", names}, {"units", units}, {"rows", rows}};
  };
  EXPECT_EQ(json::parse(t.text(cols)), expected());  // empty: "rows": []
  for (int r = 0; r < 5; ++r) {
    cols[0].push_back(0.1 * r);
    cols[1].push_back(r == 3 ? std::nan("") : 1.0 / (r + 3.0));
    cols[2].push_back(96300.0 + r);
    if (r % 2 == 0) {
      const std::string text = t.text(cols);
      EXPECT_EQ(text.find("\"columns\""), 1u);  // nlohmann's key order: columns, rows, units
      const json back = json::parse(text);
      ASSERT_EQ(back["rows"].size(), cols[0].size());
      EXPECT_EQ(back, json::parse(expected().dump()));
      for (std::size_t q = 0; q < cols[0].size(); ++q) EXPECT_EQ(back["rows"][q][1].is_null(), q == 3) << q;
    }
  }
}

TEST(JsonTable, ColumnsReplacedByShorterOnesAreRenderedAgain) {
  api::JsonTable t({"a"}, {"-"});
  std::vector<std::vector<double>> cols = {{1.0, 2.0, 3.0}};
  t.text(cols);
  cols = {{5.0}};  // e.g. a series restored from an earlier checkpoint
  EXPECT_EQ(json::parse(t.text(cols))["rows"], json::parse("[[5.0]]"));
}
