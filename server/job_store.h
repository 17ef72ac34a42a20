// job_store.h: durable job records. Every record lives in memory (the daemon reads from there)
// and in SQLite (DATA/demd.sqlite, WAL, synchronous=FULL) so that a restart finds it again.
//
// Threads: every public method of JobStore may be called from any thread; one internal mutex
// serialises them (the SQLite connection is used only under it).
#pragma once
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

struct sqlite3;

namespace server {

enum class JobState { kQueued, kRunning, kSucceeded, kFailed, kCancelled };
const char* to_string(JobState s);
std::optional<JobState> parse_state(const std::string& s);
inline bool is_terminal(JobState s) {
  return s == JobState::kSucceeded || s == JobState::kFailed || s == JobState::kCancelled;
}

// Seconds since the Unix epoch (wall clock), with sub-second resolution.
double now_unix();
// "YYYY-MM-DDTHH:MM:SS.sssZ" (UTC); null for t <= 0.
nlohmann::json iso8601(double t);
// JSON text; invalid UTF-8 in strings is replaced instead of throwing.
inline std::string safe_dump(const nlohmann::json& j, int indent = -1) {
  return j.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}
// 16 lower-case hex characters from std::random_device (64 random bits).
std::string random_job_id();

struct JobRecord {
  std::string id;
  long long seq = 0;               // insertion order, strictly increasing
  JobState state = JobState::kQueued;
  int priority = 0;                // higher runs first; FIFO (by seq) within a priority
  nlohmann::json job;              // the normalised job
  std::string idempotency_key;     // empty when none was given
  std::string body_hash;           // hash of the canonical submitted body
  double created_at = 0, started_at = 0, finished_at = 0;  // unix seconds; 0 = not yet
  // Seconds the earlier attempts ran that the current one continues (a job resumed after a
  // daemon restart; 0 after a retry, which starts afresh), and when the running attempt was
  // last heard of (its last recorded progress, unix seconds; 0 = not yet).
  double earlier_run_s = 0, heard_at = 0;
  int attempts = 1;                // 1 at submission, +1 on every requeue (recovery, retry)
  bool resume = false;             // next run continues from the checkpoint
  // Live progress (from the runner's progress callback).
  double progress = 0;
  std::string phase;
  long long step = 0;
  double u_over_h = 0;
  double eta_s = -1;               // < 0: unknown
  double particle_steps_per_s = 0;
  nlohmann::json latest = nlohmann::json::object();   // {"K", "contacts"}
  nlohmann::json summary;          // the final summary (null until the run ends)
  std::string error;
  bool files_deleted = false;      // the job's folder was removed (DELETE .../files)
  // Where the current attempt runs: null for the local worker threads; the Slurm executor's
  // {"kind": "slurm", "slurm_job_id": N, ...} (server/slurm_executor.h), recorded before it
  // follows the Slurm job so that a restarted daemon re-attaches to it. Cleared by a retry.
  nlohmann::json executor;
  std::string study_id;            // the study this job is a member of ("" when none)

  nlohmann::json to_storage_json() const;  // every field, for the database
  static JobRecord from_storage_json(const nlohmann::json& j);
  nlohmann::json to_api_json() const;      // the object the HTTP API returns
};

// A study (POST /api/v1/studies): its members are jobs of the store, created with it in one
// transaction; the record itself does not change afterwards.
struct StudyMember {
  std::string job_id;
  nlohmann::json varied = nlohmann::json::object();  // pointer -> the member's value there
};

struct StudyRecord {
  std::string id;                  // 16 hex characters, like a job's
  long long seq = 0;               // insertion order among studies, strictly increasing
  std::string name;
  double created_at = 0;           // unix seconds
  int priority = 0;                // the members' priority
  std::vector<std::string> varied;   // the pointers the members differ in, in column order
  std::string replica_pointer;       // the pointer replicas differ in ("" when no replicas)
  std::vector<StudyMember> members;  // in member index order
  nlohmann::json spec;               // the submitted study body

  nlohmann::json to_storage_json() const;
  static StudyRecord from_storage_json(const nlohmann::json& j);
};

// A write the database refused (a full disk, an I/O error). Thrown by insert(); modify() keeps
// the change in memory instead and writes it at the next flush().
struct StorageError : std::runtime_error {
  StorageError(const std::string& what, bool full) : std::runtime_error(what), disk_full(full) {}
  bool disk_full;
};

class JobStore {
 public:
  // Opens or creates the database at `path` and loads every record. Where it cannot be written
  // (a full disk) it is opened read-only, with fault() set, and flush() opens it for writing
  // again once it can. Throws std::runtime_error when it cannot be read either.
  explicit JobStore(const std::string& path);
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  // The next sequence number (strictly increasing, also across restarts).
  long long next_seq();
  long long next_study_seq();  // the same for studies

  // Inserts and commits; returns only once the row is durable. Throws StorageError when the
  // database refuses the write (the record is then not stored, in memory either).
  void insert(const JobRecord& r);

  // Inserts a study and its member jobs in one transaction: all of them are durable on return,
  // or none is stored (StorageError, as insert()).
  void insert_study(const StudyRecord& study, const std::vector<JobRecord>& jobs);
  std::optional<StudyRecord> get_study(const std::string& id) const;
  // Newest first; `before_seq` > 0 starts after that study; at most `limit`, *more as list().
  std::vector<StudyRecord> list_studies(long long before_seq, size_t limit, bool* more) const;

  // Applies `fn` to the record under the store's lock; when `persist`, writes it to disk
  // (committed on return). A write the database refuses leaves the change in memory, counted
  // in unsaved() and written by flush(); it never throws for that. Returns the modified copy,
  // or nullopt when the id is unknown.
  std::optional<JobRecord> modify(const std::string& id, const std::function<void(JobRecord&)>& fn,
                                  bool persist = true);

  // Many modify() calls at once (a study's cancel or retry): while a Batch lives, modify()
  // commits without waiting for the disk (synchronous=NORMAL), and the end of the last Batch
  // makes every such write durable at once (synchronous=FULL and a checkpoint of the WAL, which
  // syncs it first): one wait for the disk instead of one per record. modify() calls of other
  // threads in the meantime are batched alike; insert() and insert_study() stay durable on
  // return (their commit syncs the WAL, the batched writes before them with it). Batches nest.
  class Batch {
   public:
    explicit Batch(JobStore& s) : s_(s) { s_.batch(+1); }
    ~Batch() { s_.batch(-1); }
    Batch(const Batch&) = delete;
    Batch& operator=(const Batch&) = delete;

   private:
    JobStore& s_;
  };

  std::optional<JobRecord> get(const std::string& id) const;
  std::optional<JobRecord> find_by_idempotency_key(const std::string& key) const;

  // Newest first (descending seq). `before_seq` > 0 starts after that record (the cursor);
  // `state` filters when set, `match` (called under the store's lock) when given. Returns at
  // most `limit` records; `*more` tells whether others follow.
  std::vector<JobRecord> list(std::optional<JobState> state, long long before_seq, size_t limit,
                              bool* more,
                              const std::function<bool(const JobRecord&)>& match = {}) const;

  // Every record, in ascending seq order.
  std::vector<JobRecord> all() const;

  // Removes the record (its row and its idempotency key); false when the id is unknown. Throws
  // StorageError when the database refuses.
  bool remove(const std::string& id);
  std::map<JobState, size_t> count_by_state() const;
  // The states of these jobs, in order (nullopt for an id the store does not hold), without
  // copying their records.
  std::vector<std::optional<JobState>> states(const std::vector<StudyMember>& members) const;
  // The same for the members of a study, without copying the study (nullopt: no such study).
  std::optional<std::vector<std::optional<JobState>>> study_states(const std::string& study_id) const;

  // Storage health: the last refused write's message ("" while writes succeed), whether it was
  // a full disk, whether the database is open read-only, and how many records wait for
  // flush(). flush() reopens a read-only database for writing and writes the waiting records;
  // true when nothing waits any more (the fault is then cleared).
  std::string fault() const;
  bool disk_full() const;
  bool read_only() const;
  size_t unsaved() const;
  bool flush();

 private:
  void open_locked(bool read_only, bool immutable = false);
  void load_locked();
  void write_locked(const JobRecord& r, bool insert);
  void write_study_locked(const StudyRecord& s);
  void inserted_locked(const JobRecord& r);
  void batch(int delta);
  std::vector<std::optional<JobState>> states_locked(const std::vector<StudyMember>& members) const;
  void synchronous_locked(bool full);  // PRAGMA synchronous=FULL or NORMAL (errors ignored)
  // The scope of a write that must be durable on return while a Batch is open (under mu_).
  struct Durable {
    JobStore& s;
    explicit Durable(JobStore& st);
    ~Durable();
  };
  void exec_locked(const char* sql);
  void fault_locked(const StorageError& e);

  mutable std::mutex mu_;
  sqlite3* db_ = nullptr;
  std::map<std::string, JobRecord> jobs_;       // by id
  std::map<long long, std::string> by_seq_;     // seq -> id
  std::map<std::string, std::string> by_key_;   // idempotency key -> id
  long long max_seq_ = 0;
  std::map<std::string, StudyRecord> studies_;  // by id
  std::map<long long, std::string> study_by_seq_;
  long long max_study_seq_ = 0;
  int batch_depth_ = 0;                         // Batches alive
  std::string path_;
  std::string fault_;
  bool disk_full_ = false;
  bool read_only_ = false;
  std::set<std::string> unsaved_;               // ids whose latest change is not on disk
};

}  // namespace server
