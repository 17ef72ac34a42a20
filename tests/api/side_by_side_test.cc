// Tests of api/side_by_side: every task runs once, on one or several threads, and an exception
// in a task reaches the caller (instead of ending the process) after the other tasks finished.
#include "api/side_by_side.h"

#include <atomic>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

TEST(SideBySide, RunsEveryTaskOnceForAnyThreadCount) {
  for (int threads : {0, 1, 2, 4}) {
    std::vector<int> out(3, 0);
    std::atomic<int> calls{0};
    api::side_by_side(threads, {[&] { out[0] = 10; ++calls; }, [&] { out[1] = 20; ++calls; },
                                [&] { out[2] = 30; ++calls; }});
    EXPECT_EQ(out, (std::vector<int>{10, 20, 30})) << threads;
    EXPECT_EQ(calls.load(), 3) << threads;
  }
}

TEST(SideBySide, AnExceptionReachesTheCallerAfterTheOtherTasks) {
  for (int threads : {1, 2}) {
    std::atomic<int> done{0};
    try {
      api::side_by_side(threads, {[&] { ++done; }, [&] { throw std::invalid_argument("bad frame"); },
                                  [&] { ++done; }});
      ADD_FAILURE() << "no exception, threads " << threads;
    } catch (const std::invalid_argument& e) {
      EXPECT_STREQ(e.what(), "bad frame");
    }
    EXPECT_EQ(done.load(), 2) << threads;
  }
  // the first failing task's exception, when several fail
  EXPECT_THROW(api::side_by_side(2, {[] { throw std::out_of_range("first"); },
                                     [] { throw std::runtime_error("second"); }}),
               std::out_of_range);
}
