// job_queue.h: the bounded job queue and its worker threads.
//
// Pending jobs wait in priority order (higher "priority" first, FIFO by submission within a
// priority); N worker threads each run one job at a time through a RunFn (api::run_job in the
// daemon, a fake in tests). State changes go to the JobStore (durably) and to the EventBus.
//
// Threads: start() and shutdown() from the owning (main) thread; submit(), cancel(), retry()
// and the accessors from any thread (HTTP handlers); the worker and watchdog threads are private.
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/job_runner.h"
#include "server/event_bus.h"
#include "server/job_store.h"
#include "server/storage_status.h"

namespace server {

using RunFn = std::function<api::RunResult(const nlohmann::json&, const api::RunOptions&,
                                           const api::RunCallbacks&)>;

struct QueueConfig {
  std::string data_dir = "data";   // jobs run in DATA/jobs/ID
  int workers = 1;
  int threads_per_job = 1;
  size_t max_queue = 1000;         // most jobs waiting in state "queued"
  double job_timeout_s = 0;        // 0: no limit; past it a running job is stopped and fails
  double checkpoint_interval_s = 30;
  double progress_persist_s = 2;   // how often live progress is written to the database
  api::PackingAccess packing = api::PackingAccess::none();  // what params.packing may name
  // the settled-packing cache (api/prepared_cache.h): its folder ("": none) and size [bytes]
  std::string prepared_dir;
  std::uint64_t prepared_max_bytes = 0;
  // When set: no job starts while it says the data folder takes no writes, and a job that
  // fails then says so in its error.
  const StorageStatus* storage = nullptr;
  // When set: at start(), the unfinished jobs it says yes to wait ahead of every other job,
  // whatever their priority (the Slurm executor: jobs whose Slurm job may still run, so that a
  // worker re-attaches to each before any new job is handed to Slurm).
  std::function<bool(const JobRecord&)> goes_first;
  // When set: called after each state event is published, on the thread that published it
  // (a worker or an HTTP thread, possibly under the queue's lock: it must not call the queue).
  std::function<void(const JobRecord&)> on_state;
};

class JobQueue {
 public:
  JobQueue(QueueConfig config, JobStore& store, EventBus& bus, RunFn run);
  ~JobQueue();  // shutdown()
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  // Recovery, then starts the workers: jobs the store holds as "queued" wait again; jobs found
  // "running" (the daemon died under them) are requeued with resume = true and attempts + 1.
  void start();

  // Stops the workers: running jobs are cancelled through their flag, checkpoint, and go back
  // to "queued" (resume = true) for the next start. Returns once every worker has ended.
  void shutdown();

  enum class Status { kOk, kExisting, kNotFound, kConflict, kFull, kStopping, kStorage };
  struct Result {
    Status status = Status::kOk;
    JobRecord record;
  };

  // Accepts a validated, normalised job: inserted durably before this returns. With an
  // idempotency key, a key seen before returns that job (kExisting) when `body_hash` matches
  // and kConflict otherwise. kFull when max_queue jobs are already waiting.
  Result submit(const nlohmann::json& normalized_job, int priority,
                const std::string& idempotency_key, const std::string& body_hash);

  // Accepts a study's validated, normalised member jobs (in member order; study.members holds
  // their varied values): the job ids are drawn here, and the study and every member are
  // inserted in one transaction, all queued, or nothing is (kFull when the queue has no room
  // for all of them, kStorage with the message in record.error when the database refuses).
  struct StudyResult {
    Status status = Status::kOk;
    StudyRecord study;
    std::string error;
  };
  StudyResult submit_study(StudyRecord study, const std::vector<nlohmann::json>& normalized_jobs);

  // Cancels a queued job at once, or a running one through its flag, waiting up to `wait` for it
  // to stop. kConflict when the job is already terminal.
  Result cancel(const std::string& id, std::chrono::milliseconds wait = std::chrono::seconds(3));

  // Requeues a failed or cancelled job (kConflict otherwise, kFull when the queue is full).
  Result retry(const std::string& id);
  // Removes a terminal job's folder (its result files, frames, series); the record stays, with
  // files_deleted. kConflict unless the job is terminal.
  Result delete_files(const std::string& id);
  // Retention: removes terminal jobs (record and folder) that finished more than keep_days ago,
  // and those beyond the newest keep_jobs terminal ones (0: no such limit). Returns how many.
  size_t prune(double keep_days, size_t keep_jobs);

  size_t queued() const;
  size_t running() const;
  double running_particle_steps_per_s() const;
  const QueueConfig& config() const { return config_; }
  std::string job_dir(const std::string& id) const;

 private:
  enum class StopReason { kNone, kUser, kShutdown, kTimeout };
  struct Running {
    std::atomic<bool> cancel{false};
    StopReason reason = StopReason::kNone;  // under mu_
    std::chrono::steady_clock::time_point started;
    double particle_steps_per_s = 0;        // under mu_
  };
  using Key = std::tuple<int, long long, std::string>;  // (-priority, seq, id)

  Key start_key(const JobRecord& r) const;  // the pending key of a job found at start()
  void worker_loop();
  void watchdog_loop();
  void run_one(const std::string& id, std::shared_ptr<Running> run);
  void publish_state(const JobRecord& r);

  const QueueConfig config_;
  JobStore& store_;
  EventBus& bus_;
  const RunFn run_;

  mutable std::mutex mu_;
  std::condition_variable cv_;        // work available / stopping
  std::condition_variable done_cv_;   // a running job ended
  std::set<Key> pending_;
  std::map<std::string, std::shared_ptr<Running>> running_;
  bool stopping_ = false;
  bool started_ = false;
  std::vector<std::thread> workers_;
  std::thread watchdog_;
};

}  // namespace server
