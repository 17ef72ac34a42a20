// slurm_executor.h: the Slurm executor (demd --executor slurm). Each job of the queue becomes one
// Slurm batch job that runs `dem run` of the job on its own folder (DATA/jobs/ID, which must be on
// a file system the compute nodes share); demd follows it through Slurm's own commands (sbatch,
// squeue, scancel) and through the files the run writes there, so that the job's events and
// record look like a local job's. docs/cluster.md says how to use it and what it does not do.
//
// Per job (the queue's RunFn, on a worker thread that waits while Slurm runs the job):
//   1. writes DATA/jobs/ID/job.json (the normalised job) and DATA/jobs/ID/slurm.sh (the batch
//      script: `dem run job.json --out DATA/jobs/ID --threads CPUS --quiet [--resume]`), submits
//      it with `sbatch --parsable` and records the Slurm job id in the job's record (SQLite:
//      JobRecord::executor) before it follows it; a record that already holds an id (the daemon
//      was restarted) is re-attached to that Slurm job instead, unless Slurm no longer knows it;
//   2. every 0.25 s reads DATA/jobs/ID/progress.json (written by `dem run`) and
//      frames/index.json, and hands what is new to the queue's progress and frame callbacks;
//   3. ends with the Slurm job: succeeded when Slurm says COMPLETED and summary.json is there,
//      failed with Slurm's state, exit code and the tail of DATA/jobs/ID/slurm-N.out otherwise.
//   A cancel (user or the daemon's --job-timeout-s) runs `scancel`; a daemon shutdown (detach())
//   leaves the Slurm job running, to be re-attached at the next start.
//
// Threads: one poller thread makes one batched `squeue` call for every followed Slurm job about
// every poll_s; run() is called from any number of worker threads at once; detach() and the
// accessors from any thread. Every member is guarded by mu_.
#pragma once
#include <atomic>
#include <condition_variable>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/job_runner.h"
#include "api/job_schema.h"
#include "server/job_queue.h"
#include "server/job_store.h"

namespace server {

struct SlurmConfig {
  std::string bin_dir;          // folder of sbatch, squeue, scancel ("": found on PATH)
  std::string dem_bin;          // the dem binary the nodes run, an absolute path
  std::string partition;        // sbatch --partition ("": the cluster's default)
  std::string account;          // sbatch --account ("": the user's default)
  long long time_limit_s = 0;   // sbatch --time [s] (0: the partition's default)
  int cpus = 1;                 // sbatch --cpus-per-task, and dem run --threads
  int max_jobs = 8;             // Slurm jobs submitted and followed at once
  double poll_s = 1.0;          // interval between squeue calls [s]
  double summary_wait_s = 10;   // how long a COMPLETED job's summary.json is waited for [s]
  // The daemon's packing folders (QueueConfig::packing), passed to dem run so that a job's
  // params.packing ("upload:ID", "job:ID", a --packing-dir path) is read on the node as the
  // daemon would read it. Set by the daemon.
  api::PackingAccess packing = api::PackingAccess::none();
  // The daemon's settled-packing cache (QueueConfig::prepared_dir), passed to dem run as its
  // --cache so that a run on a node reuses and fills the same one ("": --no-cache). Set by the
  // daemon.
  std::string prepared_dir;
};

// A partition or account name demd passes to sbatch: 1 to 64 letters, digits, '_', '.' or '-',
// not starting with '-'.
bool is_slurm_name(const std::string& s);

// Problems of a job's optional "slurm" block (per-job sbatch options), each with its JSON pointer
// under /slurm: {"partition": NAME, "time_limit_s": 1..31536000, "cpus": 1..1024}.
std::vector<api::FieldError> check_slurm_block(const nlohmann::json& block);

// A command's exit status, standard output and standard error.
struct CommandResult {
  int status = -1;  // exit status; -1 when it could not be run (error then says why)
  std::string out, err, error;
};
// Runs argv[0] (no shell) with argv, captures both outputs. Thread-safe.
CommandResult run_command(const std::vector<std::string>& argv);

class SlurmExecutor {
 public:
  SlurmExecutor(SlurmConfig config, JobStore& store);
  ~SlurmExecutor();  // stops the poller (Slurm jobs keep running)
  SlurmExecutor(const SlurmExecutor&) = delete;
  SlurmExecutor& operator=(const SlurmExecutor&) = delete;

  // Checks that the commands are there and the controller answers (`squeue --version`, `squeue
  // -h -o %i`); "" or what is wrong. Called by the daemon before it starts.
  std::string check() const;

  // The queue's RunFn: runs one job through Slurm (the steps above). Blocks until it ends, is
  // cancelled (scancel) or is detached.
  RunFn run_fn();

  // Daemon shutdown: from now on a cancelled run returns at once without scancel, leaving its
  // Slurm job running (the queue then requeues the job, and the next start re-attaches to it).
  void detach();

  // True when the record holds a Slurm job of its current attempt (it may still run): such jobs
  // go first at the queue's start (QueueConfig::goes_first).
  static bool holds_slurm_job(const JobRecord& r);

  const SlurmConfig& config() const { return config_; }

 private:
  struct Tracked {
    std::string state;      // Slurm's JOB_STATE ("" until the first squeue answer)
    std::string reason;
    int exit_raw = 0;       // squeue's exit_code: the wait status (exit << 8 | signal)
    bool unknown = false;   // squeue no longer knows the job
    int users = 0;          // run() calls following it
    int answers = 0;        // squeue answers that asked about it
  };
  api::RunResult run(const nlohmann::json& job, const api::RunOptions& opts,
                     const api::RunCallbacks& cb);
  std::string bin(const std::string& name) const;
  void poll_loop();
  void poll_once();
  long long find_by_name(const std::string& id) const;  // a Slurm job named demd-ID, or 0

  const SlurmConfig config_;
  JobStore& store_;
  mutable std::mutex mu_;
  std::condition_variable cv_;           // poller wakes; a poll answered
  std::map<long long, Tracked> tracked_;  // by Slurm job id
  bool stop_ = false;
  std::atomic<bool> detached_{false};
  std::thread poller_;
};

}  // namespace server
