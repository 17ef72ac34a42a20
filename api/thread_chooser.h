// thread_chooser.h: one thread or the job's threads, chosen run by run of steps from the time
// each took.
//
// The step is bitwise the same for any thread count, so the count is a matter of speed only, and
// the faster count depends on the machine's load: on a quiet machine two threads push the seed
// scene faster than one, but beside another busy process they wait for each other at every
// step, and the job took about twice as long as on one thread (docs/performance.md, "On a busy
// machine"). The runner, when it chooses the threads itself (numerics.threads = 0), therefore
// keeps a current count (the job's at first) and every kProbeEvery runs tries the other for one
// run. The machine's speed drifts by more than the two counts differ on a quiet machine, so the
// try is compared with the runs just before and just after it (on the current count), and the
// count changes only when the try was faster than their mean by more than kMargin.
#pragma once
#include <cstdint>

namespace api {

class ThreadChooser {
 public:
  static constexpr int kProbeEvery = 32;     // runs on the current count between two tries
  static constexpr int64_t kMinSteps = 10;   // shorter runs are not timed (too noisy)
  static constexpr double kMargin = 0.05;    // the other count must be this much faster [-]

  // max_threads: the job's thread count (1: always one thread)
  explicit ThreadChooser(int max_threads) : max_(max_threads > 1 ? max_threads : 1), current_(max_) {}

  // The thread count for the next run of steps.
  int next() const;
  // A run of `steps` steps on `threads` threads (the count next() gave) took `seconds`.
  void report(int threads, int64_t steps, double seconds);
  // Steps run on one thread and on the job's count so far, and the changes of count.
  int64_t steps_on_one() const { return steps_one_; }
  // How many times faster the job's count ran than one thread, from the latest timed run on
  // each (the tries included); 0 until both were timed.
  double gain() const { return last_one_ > 0 && last_max_ > 0 ? last_one_ / last_max_ : 0.0; }
  int64_t steps_on_max() const { return steps_max_; }
  int switches() const { return switches_; }

 private:
  int other() const { return current_ == 1 ? max_ : 1; }
  int max_;
  int current_;
  // runs on the current count since the last try; the first try comes after two runs
  int since_try_ = kProbeEvery - 2;
  bool trying_ = false;     // the next run is a try of the other count
  double before_ = 0;       // time per step of the last run on the current count [s]
  double tried_ = 0;        // of the try, awaiting the run after it [s]; 0 = none
  double last_one_ = 0, last_max_ = 0;  // time per step of the latest timed run on each [s]
  int64_t steps_one_ = 0, steps_max_ = 0;
  int switches_ = 0;
};

}  // namespace api
