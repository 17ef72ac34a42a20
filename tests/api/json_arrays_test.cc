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
