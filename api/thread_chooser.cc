// thread_chooser.cc: see thread_chooser.h.
#include "api/thread_chooser.h"

namespace api {

int ThreadChooser::next() const {
  if (max_ == 1) return 1;
  return trying_ ? other() : current_;
}

void ThreadChooser::report(int threads, int64_t steps, double seconds) {
  (threads > 1 ? steps_max_ : steps_one_) += steps;
  if (max_ == 1) return;
  const bool timed = steps >= kMinSteps && seconds > 0;
  const double t = timed ? seconds / static_cast<double>(steps) : 0;
  if (timed) (threads > 1 ? last_max_ : last_one_) = t;
  if (threads != current_) {  // the try
    trying_ = false;
    since_try_ = 0;
    tried_ = timed && before_ > 0 ? t : 0;
    return;
  }
  if (tried_ > 0 && timed) {
    // the try against the mean of the runs around it: the machine's drift cancels
    const double around = 0.5 * (before_ + t);
    if (tried_ < (1 - kMargin) * around) {
      current_ = other();
      ++switches_;
      before_ = tried_;
      tried_ = 0;
      return;
    }
  }
  if (timed) {
    tried_ = 0;  // (a try waits over untimed short runs for a timed run after it)
    before_ = t;
  }
  if (++since_try_ >= kProbeEvery) trying_ = true;
}

}  // namespace api
