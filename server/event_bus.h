// event_bus.h: the daemon's stream of job events (state, progress, frame) with global,
// strictly increasing ids, kept in a bounded in-memory ring for replay (SSE Last-Event-ID).
//
// Threads: every method may be called from any thread (workers publish, HTTP threads wait).
#pragma once
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace server {

struct Event {
  long long id = 0;
  std::string type;     // "state" | "progress" | "frame"
  std::string job_id;
  nlohmann::json data;  // always contains "job_id"
};

class EventBus {
 public:
  // Ids start after `last_id` (the daemon passes a time-based value so that ids keep growing
  // across restarts). `capacity` bounds the replay ring.
  explicit EventBus(size_t capacity = 10000, long long last_id = 0);

  // Appends an event (data gets "job_id" added) and wakes waiters. Returns its id.
  long long publish(const std::string& type, const std::string& job_id, nlohmann::json data);

  // Events with id > after (only those of `job_id` when non-empty), oldest first, without waiting.
  std::vector<Event> since(long long after, const std::string& job_id = "") const;

  // Like since(), but waits up to `timeout` for at least one. Empty on timeout or when closed.
  std::vector<Event> wait_after(long long after, const std::string& job_id,
                                std::chrono::milliseconds timeout) const;

  long long last_id() const;
  long long oldest_id() const;  // id of the oldest event in the ring (last_id()+1 when empty)
  long long dropped_through() const;  // id of the newest event the ring let go (0: none yet)
  long long first_id() const { return first_id_; }  // id of this bus's first event

  // Wakes every waiter; wait_after() returns at once from now on. Called at daemon shutdown.
  void close();
  bool closed() const;

 private:
  std::vector<Event> since_locked(long long after, const std::string& job_id) const;

  const size_t capacity_;
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  std::deque<Event> ring_;
  long long last_id_;
  long long dropped_through_ = 0;
  const long long first_id_;
  bool closed_ = false;
};

// One Server-Sent Events message: "id: N\nevent: TYPE\ndata: JSON\n\n".
std::string format_sse(const Event& e);

}  // namespace server
