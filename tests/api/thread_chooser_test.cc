// thread_chooser_test.cc: the choice between one thread and the job's threads, on synthetic
// timings (seconds per step for each count, possibly drifting from run to run).
#include "api/thread_chooser.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace api {
namespace {

struct Tally {
  int runs_on_1 = 0, runs_on_max = 0;
};

// `runs` runs of 100 steps; per_step(threads, run) gives the time per step [s]
Tally drive(ThreadChooser& c, int runs, const std::function<double(int, int)>& per_step) {
  Tally t;
  for (int r = 0; r < runs; ++r) {
    const int n = c.next();
    (n == 1 ? t.runs_on_1 : t.runs_on_max) += 1;
    c.report(n, 100, 100 * per_step(n, r));
  }
  return t;
}

TEST(ThreadChooser, OneThreadJobAlwaysRunsOneThread) {
  ThreadChooser c(1);
  Tally t = drive(c, 200, [](int, int) { return 1e-5; });
  EXPECT_EQ(t.runs_on_1, 200);
  EXPECT_EQ(c.steps_on_one(), 200 * 100);
  EXPECT_EQ(c.switches(), 0);
}

TEST(ThreadChooser, KeepsTheJobsThreadsWhenTheyAreFaster) {
  // a quiet machine: two threads take 0.8 of one thread's time; one thread is tried once every
  // kProbeEvery runs and never taken
  ThreadChooser c(2);
  const int runs = 1000;
  Tally t = drive(c, runs, [](int n, int) { return n == 2 ? 0.8e-5 : 1e-5; });
  EXPECT_EQ(c.switches(), 0);
  EXPECT_LE(t.runs_on_1, runs / ThreadChooser::kProbeEvery + 1);
  EXPECT_GE(t.runs_on_1, runs / ThreadChooser::kProbeEvery - 1);
  EXPECT_EQ(c.steps_on_one() + c.steps_on_max(), int64_t(runs) * 100);
}

TEST(ThreadChooser, GainIsOneThreadsTimeOverTheJobsFromTheLatestRunOfEach) {
  ThreadChooser c(2);
  EXPECT_EQ(c.gain(), 0.0);  // nothing timed yet
  drive(c, 2, [](int n, int) { return n == 2 ? 0.5e-5 : 1e-5; });
  EXPECT_EQ(c.gain(), 0.0);  // only the job's count so far (the first try comes after two runs)
  EXPECT_EQ(c.next(), 1);
  drive(c, 1, [](int n, int) { return n == 2 ? 0.5e-5 : 1e-5; });
  EXPECT_NEAR(c.gain(), 2.0, 1e-12);  // the try of one thread was timed
  // the machine changes: the latest runs decide
  drive(c, 2 * ThreadChooser::kProbeEvery, [](int n, int) { return n == 2 ? 0.8e-5 : 1e-5; });
  EXPECT_NEAR(c.gain(), 1.25, 1e-12);
  c.report(1, ThreadChooser::kMinSteps - 1, 1.0);  // too short to be timed: no change
  EXPECT_NEAR(c.gain(), 1.25, 1e-12);
}

TEST(ThreadChooser, FallsBackToOneThreadOnABusyMachineAndReturnsWhenItIsQuiet) {
  // beside a busy process two threads take twice one thread's time (docs/performance.md); after
  // run 400 the machine is quiet again and two threads are faster
  ThreadChooser c(2);
  int first_on_1 = -1, back_on_2 = -1;
  for (int r = 0; r < 800; ++r) {
    const int n = c.next();
    if (n == 1 && first_on_1 < 0 && c.switches() == 1) first_on_1 = r;
    const bool busy = r < 400;
    const double t = n == 1 ? 1e-5 : (busy ? 2e-5 : 0.7e-5);
    c.report(n, 100, 100 * t);
    if (!busy && back_on_2 < 0 && c.switches() == 2) back_on_2 = r;
  }
  EXPECT_EQ(c.switches(), 2);
  ASSERT_GE(first_on_1, 0);
  EXPECT_LE(first_on_1, 5);  // the first try of one thread comes after two runs
  ASSERT_GE(back_on_2, 0);
  EXPECT_LE(back_on_2 - 400, 2 * ThreadChooser::kProbeEvery);
  // most of the busy half on one thread, most of the quiet half on two
  EXPECT_GT(c.steps_on_one(), 300 * 100);
  EXPECT_GT(c.steps_on_max(), 300 * 100);
}

TEST(ThreadChooser, ADriftingMachineWithEqualCountsCausesNoSwitch) {
  // both counts equally fast while the machine speeds up by 7% per run (and, in a second
  // chooser, slows down as much): a try compared with the run before it alone would look 7%
  // faster (kMargin 5%); against the mean of the runs on both sides it is as fast (a steady
  // drift cancels; a turn of the drift just at a try would not), and the count stays
  for (double f : {0.93, 1 / 0.93}) {
    ThreadChooser c(2);
    drive(c, 300, [&](int, int r) { return 1e-5 * std::pow(f, r); });
    EXPECT_EQ(c.switches(), 0) << "drift factor per run " << f;
  }
}

TEST(ThreadChooser, ShortRunsCountButDoNotDecide) {
  // runs under kMinSteps steps are not timed: an absurdly fast short try does not switch
  ThreadChooser c(2);
  for (int r = 0; r < 100; ++r) {
    const int n = c.next();
    const int64_t steps = n == 1 ? ThreadChooser::kMinSteps - 1 : 100;
    c.report(n, steps, n == 1 ? 1e-12 : 100 * 1e-5);
  }
  EXPECT_EQ(c.switches(), 0);
  EXPECT_GT(c.steps_on_one(), 0);
}

}  // namespace
}  // namespace api
