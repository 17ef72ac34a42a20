// output_thread.h: one background thread that runs a job's output tasks (a frame's analyses and
// files) in the order they were posted, beside the time steps.
//
// A frame is a copy of the state (core/frame.h), so its analyses and files need nothing of the
// engine once it is taken: the runner posts them here and steps on while they run on a core
// that the steps leave free or hardly use (RunLoop::take_frame says when). The run waits only
// when more than `max_pending` tasks are queued, and before it relies on the files (a
// checkpoint, the result file).
#pragma once
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace api {

class OutputThread {
 public:
  // max_pending: tasks that may wait behind the running one before post() blocks (>= 1)
  explicit OutputThread(std::size_t max_pending = 2);
  // Runs the tasks still queued (an exception there is dropped, and the tasks after it), then
  // joins.
  ~OutputThread();
  OutputThread(const OutputThread&) = delete;
  OutputThread& operator=(const OutputThread&) = delete;

  // Queues a task; blocks while max_pending tasks wait. A task that fails drops the tasks queued
  // behind it (they may rely on its files), and its exception is rethrown once, by the next
  // post() (which then queues nothing) or drain(); the tasks posted after that run as usual.
  void post(std::function<void()> task);
  // Waits until every posted task has run or been dropped; rethrows a failed task's exception
  // if it was not reported yet.
  void drain();
  // Whether a task is queued or running now.
  bool busy() const;
  // Tasks queued behind the running one now.
  std::size_t queued() const;
  // Wall time the thread spent running tasks so far [s].
  double busy_s() const;

 private:
  void loop();
  void rethrow_locked(std::unique_lock<std::mutex>& lock);

  const std::size_t max_pending_;
  mutable std::mutex mu_;
  std::condition_variable wake_, done_;
  std::deque<std::function<void()>> queue_;
  bool running_ = false;  // a task is running now
  bool stop_ = false;
  std::exception_ptr error_;
  double busy_s_ = 0;
  std::thread thread_;  // last: started once the members above exist
};

}  // namespace api
