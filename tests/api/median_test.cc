// median_test.cc: api::median (api/median.h), the statistic of the accuracy tables over packings.
#include "api/median.h"

#include <gtest/gtest.h>

#include <cmath>

TEST(Median, OddEvenAndEmpty) {
  EXPECT_EQ(api::median({3.0}), 3.0);
  EXPECT_EQ(api::median({5.0, -1.0, 2.0}), 2.0);       // unsorted input, odd count
  EXPECT_EQ(api::median({4.0, 1.0, 3.0, 2.0}), 2.5);   // even count: the middle two's mean
  EXPECT_EQ(api::median({-2.0, 6.0}), 2.0);
  EXPECT_TRUE(std::isnan(api::median({})));           // no packing: no value, not a crash
}
