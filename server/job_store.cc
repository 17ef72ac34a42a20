#include "server/job_store.h"

#include <sqlite3.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <random>
#include <stdexcept>

namespace server {

using nlohmann::json;

const char* to_string(JobState s) {
  switch (s) {
    case JobState::kQueued: return "queued";
    case JobState::kRunning: return "running";
    case JobState::kSucceeded: return "succeeded";
    case JobState::kFailed: return "failed";
    case JobState::kCancelled: return "cancelled";
  }
  return "unknown";
}

std::optional<JobState> parse_state(const std::string& s) {
  for (JobState st : {JobState::kQueued, JobState::kRunning, JobState::kSucceeded,
                      JobState::kFailed, JobState::kCancelled}) {
    if (s == to_string(st)) return st;
  }
  return std::nullopt;
}

double now_unix() {
  using namespace std::chrono;
  return duration<double>(system_clock::now().time_since_epoch()).count();
}

json iso8601(double t) {
  if (t <= 0) return nullptr;
  std::time_t secs = static_cast<std::time_t>(t);
  int ms = static_cast<int>((t - static_cast<double>(secs)) * 1000.0);
  if (ms > 999) ms = 999;
  std::tm tm{};
  gmtime_r(&secs, &tm);
  char buf[80];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  return std::string(buf);
}

std::string random_job_id() {
  static thread_local std::random_device rd;
  unsigned long long v = (static_cast<unsigned long long>(rd()) << 32) ^ rd();
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", v);
  return buf;
}

json JobRecord::to_storage_json() const {
  return json{{"id", id},
              {"seq", seq},
              {"state", to_string(state)},
              {"priority", priority},
              {"job", job},
              {"idempotency_key", idempotency_key},
              {"body_hash", body_hash},
              {"created_at", created_at},
              {"started_at", started_at},
              {"finished_at", finished_at},
              {"earlier_run_s", earlier_run_s},
              {"heard_at", heard_at},
              {"attempts", attempts},
              {"resume", resume},
              {"progress", progress},
              {"phase", phase},
              {"step", step},
              {"u_over_h", u_over_h},
              {"eta_s", eta_s},
              {"particle_steps_per_s", particle_steps_per_s},
              {"latest", latest},
              {"summary", summary},
              {"error", error},
              {"files_deleted", files_deleted},
              {"executor", executor},
              {"study_id", study_id}};
}

JobRecord JobRecord::from_storage_json(const json& j) {
  JobRecord r;
  r.id = j.value("id", "");
  r.seq = j.value("seq", 0LL);
  r.state = parse_state(j.value("state", "queued")).value_or(JobState::kQueued);
  r.priority = j.value("priority", 0);
  r.job = j.value("job", json::object());
  r.idempotency_key = j.value("idempotency_key", "");
  r.body_hash = j.value("body_hash", "");
  r.created_at = j.value("created_at", 0.0);
  r.started_at = j.value("started_at", 0.0);
  r.finished_at = j.value("finished_at", 0.0);
  r.earlier_run_s = j.value("earlier_run_s", 0.0);
  r.heard_at = j.value("heard_at", 0.0);
  r.attempts = j.value("attempts", 1);
  r.resume = j.value("resume", false);
  r.progress = j.value("progress", 0.0);
  r.phase = j.value("phase", "");
  r.step = j.value("step", 0LL);
  r.u_over_h = j.value("u_over_h", 0.0);
  r.eta_s = j.value("eta_s", -1.0);
  r.particle_steps_per_s = j.value("particle_steps_per_s", 0.0);
  r.latest = j.value("latest", json::object());
  if (j.contains("summary")) r.summary = j["summary"];
  r.error = j.value("error", "");
  r.files_deleted = j.value("files_deleted", false);
  if (j.contains("executor")) r.executor = j["executor"];
  r.study_id = j.value("study_id", "");
  return r;
}

json JobRecord::to_api_json() const {
  json j{{"id", id},
         {"state", to_string(state)},
         {"priority", priority},
         {"scene", job.is_object() && job.contains("scene") ? job["scene"] : json(nullptr)},
         // the job's name and tags (in its normalised job; a job stored before they existed
         // has neither: "" and [])
         {"name", job.is_object() && job.contains("name") && job["name"].is_string() ? job["name"] : json("")},
         {"tags", job.is_object() && job.contains("tags") && job["tags"].is_array() ? job["tags"] : json::array()},
         {"progress", progress},
         {"phase", phase.empty() ? json(nullptr) : json(phase)},
         {"step", step},
         {"u_over_h", u_over_h},
         {"eta_s", eta_s < 0 ? json(nullptr) : json(eta_s)},
         {"particle_steps_per_s", particle_steps_per_s},
         {"latest", latest},
         {"summary", summary},
         {"error", error.empty() ? json(nullptr) : json(error)},
         {"created_at", iso8601(created_at)},
         {"started_at", iso8601(started_at)},
         {"finished_at", iso8601(finished_at)},
         {"elapsed_before_s", earlier_run_s},
         {"attempts", attempts},
         {"resume", resume},
         {"files_deleted", files_deleted},
         {"executor", executor},
         {"study_id", study_id.empty() ? json(nullptr) : json(study_id)},
         {"job", job}};
  return j;
}

json StudyRecord::to_storage_json() const {
  json m = json::array();
  for (const auto& x : members) m.push_back({{"job_id", x.job_id}, {"varied", x.varied}});
  return json{{"id", id}, {"seq", seq}, {"name", name}, {"created_at", created_at},
              {"priority", priority}, {"varied", varied}, {"replica_pointer", replica_pointer},
              {"members", m}, {"spec", spec}};
}

StudyRecord StudyRecord::from_storage_json(const json& j) {
  StudyRecord s;
  s.id = j.value("id", "");
  s.seq = j.value("seq", 0LL);
  s.name = j.value("name", "");
  s.created_at = j.value("created_at", 0.0);
  s.priority = j.value("priority", 0);
  s.varied = j.value("varied", std::vector<std::string>{});
  s.replica_pointer = j.value("replica_pointer", "");
  for (const auto& m : j.value("members", json::array()))
    s.members.push_back({m.value("job_id", ""), m.value("varied", json::object())});
  s.spec = j.value("spec", json::object());
  return s;
}

// ---------------------------------------------------------------------------------------------

namespace {
struct Stmt {
  sqlite3_stmt* s = nullptr;
  Stmt(sqlite3* db, const char* sql) {
    if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) != SQLITE_OK) {
      throw std::runtime_error(std::string("sqlite prepare: ") + sqlite3_errmsg(db));
    }
  }
  ~Stmt() { sqlite3_finalize(s); }
};
}  // namespace

void JobStore::open_locked(bool read_only, bool immutable) {
  sqlite3* db = nullptr;
  const int flags = (read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE) |
                    SQLITE_OPEN_FULLMUTEX | (immutable ? SQLITE_OPEN_URI : 0);
  // immutable: the database file alone, with no lock and no WAL index to create (what a full
  // disk still allows); a WAL left by a crash is not read then
  const std::string name = immutable ? "file:" + path_ + "?immutable=1" : path_;
  if (sqlite3_open_v2(name.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    std::string msg = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw std::runtime_error("cannot open job database " + path_ + ": " + msg);
  }
  sqlite3* old = db_;
  db_ = db;
  try {
    sqlite3_busy_timeout(db_, 5000);
    if (!read_only) {
      exec_locked("PRAGMA journal_mode=WAL");
      exec_locked("PRAGMA synchronous=FULL");
      exec_locked(
          "CREATE TABLE IF NOT EXISTS jobs ("
          " id TEXT PRIMARY KEY,"
          " seq INTEGER NOT NULL UNIQUE,"
          " state TEXT NOT NULL,"
          " idem_key TEXT,"
          " data TEXT NOT NULL)");
      exec_locked("CREATE UNIQUE INDEX IF NOT EXISTS jobs_idem ON jobs(idem_key) WHERE idem_key IS NOT NULL");
      exec_locked(
          "CREATE TABLE IF NOT EXISTS studies ("
          " id TEXT PRIMARY KEY,"
          " seq INTEGER NOT NULL UNIQUE,"
          " data TEXT NOT NULL)");
    }
  } catch (...) {
    sqlite3_close(db_);
    db_ = old;
    throw;
  }
  if (old) sqlite3_close(old);
  read_only_ = read_only;
}

JobStore::JobStore(const std::string& path) : path_(path) {
  try {
    open_locked(false, false);
    load_locked();
    return;
  } catch (const std::exception& e) {
    // a full disk (or a folder that refuses writes) still lets the jobs be read: serve them
    // read-only rather than fail to start
    fault_ = std::string("the job database cannot be written (") + e.what() + ")";
    disk_full_ = fault_.find("full") != std::string::npos || fault_.find("I/O") != std::string::npos;
  }
  try {
    open_locked(true, false);
    load_locked();
  } catch (const std::exception&) {
    open_locked(true, true);  // throws when the file cannot be read at all
    load_locked();
  }
}

void JobStore::load_locked() {
  jobs_.clear();
  by_seq_.clear();
  by_key_.clear();
  Stmt st(db_, "SELECT data FROM jobs ORDER BY seq");
  while (sqlite3_step(st.s) == SQLITE_ROW) {
    const char* txt = reinterpret_cast<const char*>(sqlite3_column_text(st.s, 0));
    json j = json::parse(txt ? txt : "{}", nullptr, false);
    if (j.is_discarded()) continue;
    JobRecord r = JobRecord::from_storage_json(j);
    if (r.id.empty()) continue;
    max_seq_ = std::max(max_seq_, r.seq);
    by_seq_[r.seq] = r.id;
    if (!r.idempotency_key.empty()) by_key_[r.idempotency_key] = r.id;
    jobs_[r.id] = std::move(r);
  }
  studies_.clear();
  study_by_seq_.clear();
  // a database of a daemon without studies (or opened read-only before it had them) has no
  // studies table: there are no studies then
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT data FROM studies ORDER BY seq", -1, &raw, nullptr) != SQLITE_OK) {
    sqlite3_finalize(raw);
    return;
  }
  while (sqlite3_step(raw) == SQLITE_ROW) {
    const char* txt = reinterpret_cast<const char*>(sqlite3_column_text(raw, 0));
    json j = json::parse(txt ? txt : "{}", nullptr, false);
    if (j.is_discarded()) continue;
    StudyRecord s = StudyRecord::from_storage_json(j);
    if (s.id.empty()) continue;
    max_study_seq_ = std::max(max_study_seq_, s.seq);
    study_by_seq_[s.seq] = s.id;
    studies_[s.id] = std::move(s);
  }
  sqlite3_finalize(raw);
}

JobStore::~JobStore() {
  if (db_) sqlite3_close(db_);
}

void JobStore::exec_locked(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error(std::string("sqlite: ") + msg + " in: " + sql);
  }
}

void JobStore::fault_locked(const StorageError& e) {
  fault_ = e.what();
  disk_full_ = e.disk_full;
}

std::string JobStore::fault() const {
  std::lock_guard<std::mutex> lock(mu_);
  return fault_;
}

bool JobStore::disk_full() const {
  std::lock_guard<std::mutex> lock(mu_);
  return disk_full_;
}

bool JobStore::read_only() const {
  std::lock_guard<std::mutex> lock(mu_);
  return read_only_;
}

size_t JobStore::unsaved() const {
  std::lock_guard<std::mutex> lock(mu_);
  return unsaved_.size();
}

bool JobStore::flush() {
  std::lock_guard<std::mutex> lock(mu_);
  if (read_only_) {
    try {
      open_locked(false);
    } catch (const std::exception& e) {
      fault_ = std::string("the job database cannot be written (") + e.what() + ")";
      return false;
    }
  }
  while (!unsaved_.empty()) {
    const std::string id = *unsaved_.begin();
    auto it = jobs_.find(id);
    if (it != jobs_.end()) {
      try {
        // a record inserted while the database refused writes does not exist on disk: only
        // records that insert() stored reach here, so an UPDATE finds its row
        write_locked(it->second, false);
      } catch (const StorageError& e) {
        fault_locked(e);
        return false;
      }
    }
    unsaved_.erase(id);
  }
  fault_.clear();
  disk_full_ = false;
  return true;
}

long long JobStore::next_seq() {
  std::lock_guard<std::mutex> lock(mu_);
  return ++max_seq_;
}

long long JobStore::next_study_seq() {
  std::lock_guard<std::mutex> lock(mu_);
  return ++max_study_seq_;
}

void JobStore::write_locked(const JobRecord& r, bool insert) {
  const char* sql = insert
      ? "INSERT INTO jobs (id, seq, state, idem_key, data) VALUES (?1, ?2, ?3, ?4, ?5)"
      : "UPDATE jobs SET seq = ?2, state = ?3, idem_key = ?4, data = ?5 WHERE id = ?1";
  if (read_only_) throw StorageError("sqlite write: " + fault_, disk_full_);
  Stmt st(db_, sql);
  std::string data = r.to_storage_json().dump();
  sqlite3_bind_text(st.s, 1, r.id.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(st.s, 2, r.seq);
  sqlite3_bind_text(st.s, 3, to_string(r.state), -1, SQLITE_STATIC);
  if (r.idempotency_key.empty()) {
    sqlite3_bind_null(st.s, 4);
  } else {
    sqlite3_bind_text(st.s, 4, r.idempotency_key.c_str(), -1, SQLITE_TRANSIENT);
  }
  sqlite3_bind_text(st.s, 5, data.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE) {
    const int code = sqlite3_extended_errcode(db_) & 0xff;
    throw StorageError(std::string("sqlite write: ") + sqlite3_errmsg(db_),
                       code == SQLITE_FULL);
  }
}

void JobStore::synchronous_locked(bool full) {
  if (db_ && !read_only_)
    sqlite3_exec(db_, full ? "PRAGMA synchronous=FULL" : "PRAGMA synchronous=NORMAL", nullptr, nullptr, nullptr);
}

JobStore::Durable::Durable(JobStore& st) : s(st) {
  if (s.batch_depth_ > 0) s.synchronous_locked(true);
}

JobStore::Durable::~Durable() {
  if (s.batch_depth_ > 0) s.synchronous_locked(false);
}

void JobStore::batch(int delta) {
  std::lock_guard<std::mutex> lock(mu_);
  const int before = batch_depth_;
  batch_depth_ += delta;
  if (before == 0 && batch_depth_ > 0) synchronous_locked(false);
  if (before > 0 && batch_depth_ == 0 && db_) {
    synchronous_locked(true);
    // the checkpoint syncs the WAL before it copies it back: every batched commit is durable
    sqlite3_wal_checkpoint_v2(db_, nullptr, SQLITE_CHECKPOINT_FULL, nullptr, nullptr);
  }
}

void JobStore::insert(const JobRecord& r) {
  std::lock_guard<std::mutex> lock(mu_);
  if (jobs_.count(r.id)) throw std::runtime_error("duplicate job id " + r.id);
  try {
    Durable durable(*this);
    write_locked(r, true);  // autocommit: durable on return (synchronous=FULL)
  } catch (const StorageError& e) {
    fault_locked(e);
    throw;
  }
  inserted_locked(r);
}

// A record the database took: the fault goes once nothing waits for flush(), and the record is
// indexed.
void JobStore::inserted_locked(const JobRecord& r) {
  if (unsaved_.empty()) {
    fault_.clear();
    disk_full_ = false;
  }
  max_seq_ = std::max(max_seq_, r.seq);
  by_seq_[r.seq] = r.id;
  if (!r.idempotency_key.empty()) by_key_[r.idempotency_key] = r.id;
  jobs_[r.id] = r;
}

void JobStore::write_study_locked(const StudyRecord& s) {
  Stmt st(db_, "INSERT INTO studies (id, seq, data) VALUES (?1, ?2, ?3)");
  std::string data = s.to_storage_json().dump();
  sqlite3_bind_text(st.s, 1, s.id.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(st.s, 2, s.seq);
  sqlite3_bind_text(st.s, 3, data.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE) {
    const int code = sqlite3_extended_errcode(db_) & 0xff;
    throw StorageError(std::string("sqlite write: ") + sqlite3_errmsg(db_), code == SQLITE_FULL);
  }
}

void JobStore::insert_study(const StudyRecord& study, const std::vector<JobRecord>& jobs) {
  std::lock_guard<std::mutex> lock(mu_);
  if (studies_.count(study.id)) throw std::runtime_error("duplicate study id " + study.id);
  for (const JobRecord& r : jobs)
    if (jobs_.count(r.id)) throw std::runtime_error("duplicate job id " + r.id);
  auto step = [this](const char* sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
      std::string msg = err ? err : "unknown error";
      sqlite3_free(err);
      throw StorageError(std::string("sqlite write: ") + msg,
                         (sqlite3_extended_errcode(db_) & 0xff) == SQLITE_FULL);
    }
  };
  Durable durable(*this);  // a Batch may be open: this commit waits for the disk all the same
  try {
    if (read_only_) throw StorageError("sqlite write: " + fault_, disk_full_);
    step("BEGIN IMMEDIATE");
    try {
      for (const JobRecord& r : jobs) write_locked(r, true);
      write_study_locked(study);
      step("COMMIT");  // synchronous=FULL: every row is durable on return
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw;
    }
  } catch (const StorageError& e) {
    fault_locked(e);
    throw;
  }
  for (const JobRecord& r : jobs) inserted_locked(r);
  max_study_seq_ = std::max(max_study_seq_, study.seq);
  study_by_seq_[study.seq] = study.id;
  studies_[study.id] = study;
}

std::optional<StudyRecord> JobStore::get_study(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = studies_.find(id);
  if (it == studies_.end()) return std::nullopt;
  return it->second;
}

std::vector<StudyRecord> JobStore::list_studies(long long before_seq, size_t limit,
                                                bool* more) const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<StudyRecord> out;
  if (more) *more = false;
  auto it = before_seq > 0 ? study_by_seq_.lower_bound(before_seq) : study_by_seq_.end();
  while (it != study_by_seq_.begin()) {
    --it;
    if (out.size() == limit) {
      if (more) *more = true;
      break;
    }
    out.push_back(studies_.at(it->second));
  }
  return out;
}

std::optional<JobRecord> JobStore::modify(const std::string& id,
                                          const std::function<void(JobRecord&)>& fn,
                                          bool persist) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  fn(it->second);
  if (persist) {
    try {
      write_locked(it->second, false);
      unsaved_.erase(id);
      if (unsaved_.empty()) {
        fault_.clear();
        disk_full_ = false;
      }
    } catch (const StorageError& e) {
      fault_locked(e);
      unsaved_.insert(id);
    }
  }
  return it->second;
}

std::optional<JobRecord> JobStore::get(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return it->second;
}

std::optional<JobRecord> JobStore::find_by_idempotency_key(const std::string& key) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = by_key_.find(key);
  if (it == by_key_.end()) return std::nullopt;
  return jobs_.at(it->second);
}

std::vector<JobRecord> JobStore::list(std::optional<JobState> state, long long before_seq,
                                      size_t limit, bool* more,
                                      const std::function<bool(const JobRecord&)>& match) const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<JobRecord> out;
  if (more) *more = false;
  auto it = before_seq > 0 ? by_seq_.lower_bound(before_seq) : by_seq_.end();
  while (it != by_seq_.begin()) {
    --it;
    const JobRecord& r = jobs_.at(it->second);
    if (state && r.state != *state) continue;
    if (match && !match(r)) continue;
    if (out.size() == limit) {
      if (more) *more = true;
      break;
    }
    out.push_back(r);
  }
  return out;
}

bool JobStore::remove(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return false;
  if (read_only_) throw StorageError("sqlite write: " + fault_, disk_full_);
  Stmt st(db_, "DELETE FROM jobs WHERE id = ?1");
  sqlite3_bind_text(st.s, 1, id.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(st.s) != SQLITE_DONE) {
    StorageError e(std::string("sqlite write: ") + sqlite3_errmsg(db_),
                   (sqlite3_extended_errcode(db_) & 0xff) == SQLITE_FULL);
    fault_locked(e);
    throw e;
  }
  by_seq_.erase(it->second.seq);
  if (!it->second.idempotency_key.empty()) by_key_.erase(it->second.idempotency_key);
  unsaved_.erase(id);
  jobs_.erase(it);
  return true;
}

std::vector<JobRecord> JobStore::all() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<JobRecord> out;
  out.reserve(jobs_.size());
  for (const auto& [seq, id] : by_seq_) out.push_back(jobs_.at(id));
  return out;
}

std::vector<std::optional<JobState>> JobStore::states(const std::vector<StudyMember>& members) const {
  std::lock_guard<std::mutex> lock(mu_);
  return states_locked(members);
}

std::optional<std::vector<std::optional<JobState>>> JobStore::study_states(
    const std::string& study_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = studies_.find(study_id);
  if (it == studies_.end()) return std::nullopt;
  return states_locked(it->second.members);
}

std::vector<std::optional<JobState>> JobStore::states_locked(
    const std::vector<StudyMember>& members) const {
  std::vector<std::optional<JobState>> out;
  out.reserve(members.size());
  for (const auto& m : members) {
    auto it = jobs_.find(m.job_id);
    out.push_back(it == jobs_.end() ? std::nullopt : std::optional<JobState>(it->second.state));
  }
  return out;
}

std::map<JobState, size_t> JobStore::count_by_state() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::map<JobState, size_t> out;
  for (JobState st : {JobState::kQueued, JobState::kRunning, JobState::kSucceeded,
                      JobState::kFailed, JobState::kCancelled}) {
    out[st] = 0;
  }
  for (const auto& [id, r] : jobs_) out[r.state]++;
  return out;
}

}  // namespace server
