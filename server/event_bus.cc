#include "server/event_bus.h"

#include "server/job_store.h"

#include <algorithm>

namespace server {

EventBus::EventBus(size_t capacity, long long last_id)
    : capacity_(std::max<size_t>(capacity, 1)), last_id_(last_id), first_id_(last_id + 1) {}

long long EventBus::publish(const std::string& type, const std::string& job_id,
                            nlohmann::json data) {
  if (!data.is_object()) data = nlohmann::json{{"value", data}};
  data["job_id"] = job_id;
  long long id;
  {
    std::lock_guard<std::mutex> lock(mu_);
    id = ++last_id_;
    ring_.push_back(Event{id, type, job_id, std::move(data)});
    while (ring_.size() > capacity_) {
      dropped_through_ = ring_.front().id;
      ring_.pop_front();
    }
  }
  cv_.notify_all();
  return id;
}

std::vector<Event> EventBus::since_locked(long long after, const std::string& job_id) const {
  std::vector<Event> out;
  // Ids in the ring are consecutive: jump straight to the first one after `after`.
  size_t start = 0;
  if (!ring_.empty() && after >= ring_.front().id) {
    start = static_cast<size_t>(after - ring_.front().id + 1);
  }
  for (size_t i = start; i < ring_.size(); ++i) {
    if (job_id.empty() || ring_[i].job_id == job_id) out.push_back(ring_[i]);
  }
  return out;
}

std::vector<Event> EventBus::since(long long after, const std::string& job_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  return since_locked(after, job_id);
}

std::vector<Event> EventBus::wait_after(long long after, const std::string& job_id,
                                        std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mu_);
  auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!closed_) {
    if (last_id_ > after) {
      auto out = since_locked(after, job_id);
      if (!out.empty()) return out;
      after = last_id_;  // nothing for this filter yet; wait for newer ones
    }
    if (cv_.wait_until(lock, deadline) == std::cv_status::timeout) break;
  }
  return {};
}

long long EventBus::last_id() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_id_;
}

long long EventBus::dropped_through() const {
  std::lock_guard<std::mutex> lock(mu_);
  return dropped_through_;
}

long long EventBus::oldest_id() const {
  std::lock_guard<std::mutex> lock(mu_);
  return ring_.empty() ? last_id_ + 1 : ring_.front().id;
}

void EventBus::close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    closed_ = true;
  }
  cv_.notify_all();
}

bool EventBus::closed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return closed_;
}

std::string format_sse(const Event& e) {
  return "id: " + std::to_string(e.id) + "\nevent: " + e.type + "\ndata: " + safe_dump(e.data) +
         "\n\n";
}

}  // namespace server
