// output_thread.cc: see output_thread.h.
#include "api/output_thread.h"

#include <algorithm>
#include <chrono>
#include <utility>

namespace api {

OutputThread::OutputThread(std::size_t max_pending)
    : max_pending_(std::max<std::size_t>(1, max_pending)), thread_([this] { loop(); }) {}

OutputThread::~OutputThread() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void OutputThread::rethrow_locked(std::unique_lock<std::mutex>& lock) {
  if (!error_) return;
  std::exception_ptr e = std::exchange(error_, nullptr);
  lock.unlock();
  std::rethrow_exception(e);
}

void OutputThread::post(std::function<void()> task) {
  std::unique_lock<std::mutex> lock(mu_);
  done_.wait(lock, [&] { return queue_.size() < max_pending_ || error_; });
  rethrow_locked(lock);
  queue_.push_back(std::move(task));
  lock.unlock();
  wake_.notify_one();
}

void OutputThread::drain() {
  std::unique_lock<std::mutex> lock(mu_);
  done_.wait(lock, [&] { return queue_.empty() && !running_; });
  rethrow_locked(lock);
}

std::size_t OutputThread::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return queue_.size();
}

bool OutputThread::busy() const {
  std::lock_guard<std::mutex> lock(mu_);
  return running_ || !queue_.empty();
}

double OutputThread::busy_s() const {
  std::lock_guard<std::mutex> lock(mu_);
  return busy_s_;
}

void OutputThread::loop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stop_, and nothing left
    std::function<void()> task = std::move(queue_.front());
    queue_.pop_front();
    running_ = true;
    lock.unlock();
    done_.notify_all();  // a place in the queue is free: a post() waiting for one goes on
    const auto t0 = std::chrono::steady_clock::now();
    std::exception_ptr err;
    try {
      task();
    } catch (...) {
      err = std::current_exception();
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    lock.lock();
    running_ = false;
    busy_s_ += s;
    if (err) {
      if (!error_) error_ = err;  // the first unreported one
      queue_.clear();             // the tasks behind a failed one are dropped
    }
    done_.notify_all();
  }
}

}  // namespace api
