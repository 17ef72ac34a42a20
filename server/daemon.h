// daemon.h: demd's command line and the daemon itself (store + queue + event bus + HTTP server),
// so that tests can run a real daemon in-process on a free loopback port.
//
// Threads: construct, start() and stop() from one owning thread; port() from any.
#pragma once
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "server/event_bus.h"
#include "server/http_api.h"
#include "server/job_queue.h"
#include "server/job_store.h"
#include "server/slurm_executor.h"
#include "server/storage_status.h"

#ifndef DEMD_WEB_DIR
#define DEMD_WEB_DIR "web"
#endif

namespace httplib {
class Server;
}

namespace server {

struct DaemonOptions {
  std::string host = "127.0.0.1";
  int port = 8080;                  // 0: any free port (see Daemon::port())
  std::string data_dir = "data";
  int workers = 0;                  // 0: from the core count
  int threads_per_job = 0;          // 0: cores / workers
  std::string web_dir = DEMD_WEB_DIR;
  std::string token_file;
  size_t max_body = 1 << 20;
  size_t max_queue = 1000;
  size_t max_study_members = 1000;  // most member jobs of one study
  long long max_particles = 2'000'000;
  double job_timeout_s = 0;         // 0: none
  std::string packing_dir;          // folder a job's params.packing path may name (empty: none)
  size_t max_packing_bytes = 64u << 20;  // largest packing upload or import [bytes]
  int max_streams = 32;             // event streams open at once
  std::uint64_t min_free_bytes = 64u << 20;  // below this free space new jobs get 507
  double keep_days = 0;             // retention: ended jobs older than this go (0: kept)
  long long keep_jobs = 0;          // retention: ended jobs beyond the newest N go (0: kept)
  std::uint64_t settled_cache_bytes = 4ull << 30;  // DATA/settled's size (0: no cache) [bytes]
  std::vector<std::string> allowed_hosts;  // --allow-host, besides the loopback names
  // Where jobs run: "local" (the worker threads) or "slurm" (server/slurm_executor.h, with the
  // options below; --workers and --threads-per-job then come from --slurm-max-jobs and
  // --slurm-cpus).
  std::string executor = "local";
  SlurmConfig slurm;                // dem_bin "": the dem next to demd
  // Not on the command line (tests tune these):
  std::string token;                // used when token_file is empty
  int sse_keepalive_ms = 10000;
  double checkpoint_interval_s = 30;
  int http_threads = 64;
  int header_deadline_ms = 5000;    // a request's header must arrive whole within this
  int storage_check_ms = 2000;      // how often the storage monitor looks at the data folder
  int prune_interval_ms = 60000;    // how often retention runs (when keep_days or keep_jobs)
  int data_size_interval_ms = 30000;  // how often the data folder's size is summed
};

// Parses demd's arguments (argv[0] is skipped). Returns "" or an error message; "help" for --help.
std::string parse_daemon_args(int argc, char** argv, DaemonOptions* out);
std::string daemon_usage();

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& host);

class Daemon {
 public:
  explicit Daemon(DaemonOptions options, RunFn run = nullptr);  // nullptr: api::run_job
  ~Daemon();  // stop()
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Opens the store, recovers jobs, binds and starts serving. False with *error on failure
  // (a non-loopback address without a token, an unreadable token file, a busy port, ...).
  bool start(std::string* error);

  // Stops accepting, ends event streams, cancels running jobs (they go back to "queued" and
  // resume at the next start) and waits for the workers. Idempotent.
  void stop();

  int port() const { return port_; }
  std::string base_url() const;
  Api& api() { return *api_; }
  JobQueue& queue() { return *queue_; }
  JobStore& store() { return *store_; }
  EventBus& bus() { return *bus_; }
  const DaemonOptions& options() const { return opt_; }

 private:
  DaemonOptions opt_;
  RunFn run_;
  std::unique_ptr<JobStore> store_;
  std::unique_ptr<EventBus> bus_;
  std::unique_ptr<SlurmExecutor> slurm_;  // --executor slurm; outlives the queue that calls it
  std::unique_ptr<JobQueue> queue_;
  std::unique_ptr<Api> api_;
  std::unique_ptr<httplib::Server> http_;
  std::thread listen_thread_;
  std::atomic<int> port_{0};
  bool started_ = false;
  bool stopped_ = false;
  int lock_fd_ = -1;  // DATA/demd.lock, held (flock) while this daemon runs
  StorageStatus storage_;
  std::thread monitor_;  // the storage monitor: check_storage() every storage_check_ms
  std::atomic<bool> monitor_stop_{false};
  void check_storage();
  std::uint64_t data_bytes_ = 0;  // the last sum of the data folder's files
  std::chrono::steady_clock::time_point sized_at_{}, pruned_at_{};
};

}  // namespace server
