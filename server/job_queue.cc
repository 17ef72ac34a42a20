#include "server/job_queue.h"

#include <cstdio>
#include <algorithm>
#include <filesystem>

namespace server {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {
void log_state(const JobRecord& r, const std::string& extra = "") {
  std::fprintf(stderr, "demd: job %s %s (attempt %d)%s%s\n", r.id.c_str(), to_string(r.state),
               r.attempts, extra.empty() ? "" : ": ", extra.c_str());
}
}  // namespace

JobQueue::JobQueue(QueueConfig config, JobStore& store, EventBus& bus, RunFn run)
    : config_(std::move(config)), store_(store), bus_(bus), run_(std::move(run)) {}

JobQueue::~JobQueue() { shutdown(); }

std::string JobQueue::job_dir(const std::string& id) const {
  return (fs::path(config_.data_dir) / "jobs" / id).string();
}

void JobQueue::publish_state(const JobRecord& r) {
  json data = r.to_api_json();
  data.erase("job");
  bus_.publish("state", r.id, std::move(data));
  if (config_.on_state) config_.on_state(r);
}

JobQueue::Key JobQueue::start_key(const JobRecord& r) const {
  // priorities lie in [-1000, 1000]: one below -1000 sorts ahead of all of them
  const bool first = config_.goes_first && config_.goes_first(r);
  return Key{first ? -1'000'000 - r.priority : -r.priority, r.seq, r.id};
}

void JobQueue::start() {
  std::lock_guard<std::mutex> lock(mu_);
  if (started_) return;
  started_ = true;
  for (const JobRecord& r : store_.all()) {
    if (r.state == JobState::kRunning) {
      auto rec = store_.modify(r.id, [](JobRecord& x) {
        x.state = JobState::kQueued;
        x.resume = true;
        x.attempts += 1;
        // it ran until it was last heard of (its last recorded progress)
        if (x.started_at > 0) x.earlier_run_s += std::max(0.0, x.heard_at - x.started_at);
      });
      log_state(*rec, "recovered after an unclean stop, will resume");
      pending_.insert(start_key(*rec));
    } else if (r.state == JobState::kQueued) {
      pending_.insert(start_key(r));
    }
  }
  int n = std::max(1, config_.workers);
  for (int i = 0; i < n; ++i) workers_.emplace_back([this] { worker_loop(); });
  watchdog_ = std::thread([this] { watchdog_loop(); });
}

void JobQueue::shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) {
      // Already stopping (or stopped): fall through to join whatever is left.
    }
    stopping_ = true;
    for (auto& [id, run] : running_) {
      if (run->reason == StopReason::kNone) run->reason = StopReason::kShutdown;
      run->cancel = true;
    }
  }
  cv_.notify_all();
  done_cv_.notify_all();
  for (auto& t : workers_) {
    if (t.joinable()) t.join();
  }
  workers_.clear();
  if (watchdog_.joinable()) watchdog_.join();
}

JobQueue::Result JobQueue::submit(const json& normalized_job, int priority,
                                  const std::string& idempotency_key,
                                  const std::string& body_hash) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!idempotency_key.empty()) {
    if (auto existing = store_.find_by_idempotency_key(idempotency_key)) {
      return {existing->body_hash == body_hash ? Status::kExisting : Status::kConflict,
              *existing};
    }
  }
  if (stopping_) return {Status::kStopping, {}};
  if (pending_.size() >= config_.max_queue) return {Status::kFull, {}};
  JobRecord r;
  do {
    r.id = random_job_id();
  } while (store_.get(r.id));
  r.seq = store_.next_seq();
  r.state = JobState::kQueued;
  r.priority = priority;
  r.job = normalized_job;
  r.idempotency_key = idempotency_key;
  r.body_hash = body_hash;
  r.created_at = now_unix();
  r.attempts = 1;
  try {
    store_.insert(r);  // durable before anyone hears of the job
  } catch (const StorageError& e) {
    Result res{Status::kStorage, {}};
    res.record.error = e.what();
    return res;
  }
  pending_.insert(Key{-r.priority, r.seq, r.id});
  // "queued" is published before a worker can take the job (it needs mu_), so that a job's
  // events always start with it; publishing takes only the bus's own lock
  publish_state(r);
  lock.unlock();
  cv_.notify_all();
  log_state(r);
  return {Status::kOk, r};
}

JobQueue::StudyResult JobQueue::submit_study(StudyRecord study,
                                             const std::vector<json>& normalized_jobs) {
  std::unique_lock<std::mutex> lock(mu_);
  if (stopping_) return {Status::kStopping, {}, ""};
  if (pending_.size() + normalized_jobs.size() > config_.max_queue) return {Status::kFull, {}, ""};
  do {
    study.id = random_job_id();
  } while (store_.get_study(study.id));
  study.seq = store_.next_study_seq();
  study.created_at = now_unix();
  std::vector<JobRecord> recs;
  std::set<std::string> ids;
  for (size_t k = 0; k < normalized_jobs.size(); ++k) {
    JobRecord r;
    do {
      r.id = random_job_id();
    } while (store_.get(r.id) || !ids.insert(r.id).second);
    r.seq = store_.next_seq();
    r.priority = study.priority;
    r.job = normalized_jobs[k];
    r.created_at = study.created_at;
    r.study_id = study.id;
    study.members.at(k).job_id = r.id;
    recs.push_back(std::move(r));
  }
  try {
    store_.insert_study(study, recs);  // durable before anyone hears of the study
  } catch (const StorageError& e) {
    return {Status::kStorage, {}, e.what()};
  }
  for (const JobRecord& r : recs) {
    pending_.insert(Key{-r.priority, r.seq, r.id});
    publish_state(r);  // before a worker can take it, as in submit
  }
  lock.unlock();
  cv_.notify_all();
  std::fprintf(stderr, "demd: study %s queued with %zu members\n", study.id.c_str(), recs.size());
  return {Status::kOk, study, ""};
}

JobQueue::Result JobQueue::cancel(const std::string& id, std::chrono::milliseconds wait) {
  std::unique_lock<std::mutex> lock(mu_);
  auto rec = store_.get(id);
  if (!rec) return {Status::kNotFound, {}};
  // a job whose terminal state is recorded is over, even while its worker is still leaving the
  // running set (terminal states never change except by retry)
  if (rec->state == JobState::kSucceeded || rec->state == JobState::kFailed ||
      rec->state == JobState::kCancelled)
    return {Status::kConflict, *rec};
  auto rit = running_.find(id);
  if (rit != running_.end()) {
    std::shared_ptr<Running> run = rit->second;
    if (run->reason == StopReason::kNone) run->reason = StopReason::kUser;
    run->cancel = true;
    done_cv_.wait_for(lock, wait, [&] { return running_.count(id) == 0; });
    return {Status::kOk, *store_.get(id)};
  }
  // by id: a job that went first at start() waits under another key than its priority's
  auto pit = std::find_if(pending_.begin(), pending_.end(),
                          [&](const Key& k) { return std::get<2>(k) == id; });
  if (pit != pending_.end()) {
    pending_.erase(pit);
    auto r = store_.modify(id, [](JobRecord& x) {
      x.state = JobState::kCancelled;
      x.finished_at = now_unix();
    });
    lock.unlock();
    log_state(*r, "cancelled while queued");
    publish_state(*r);
    return {Status::kOk, *r};
  }
  return {Status::kConflict, *rec};
}

JobQueue::Result JobQueue::retry(const std::string& id) {
  std::unique_lock<std::mutex> lock(mu_);
  auto rec = store_.get(id);
  if (!rec) return {Status::kNotFound, {}};
  if (rec->state != JobState::kFailed && rec->state != JobState::kCancelled) {
    return {Status::kConflict, *rec};
  }
  if (stopping_) return {Status::kStopping, *rec};
  if (pending_.size() >= config_.max_queue) return {Status::kFull, *rec};
  // A retry starts afresh: the outputs of the failed or cancelled attempt go.
  std::error_code ec;
  fs::remove_all(job_dir(id), ec);
  auto r = store_.modify(id, [](JobRecord& x) {
    x.state = JobState::kQueued;
    x.attempts += 1;
    x.resume = false;
    x.error.clear();
    x.summary = nullptr;
    x.progress = 0;
    x.phase.clear();
    x.step = 0;
    x.eta_s = -1;
    x.particle_steps_per_s = 0;
    x.started_at = 0;
    x.finished_at = 0;
    x.earlier_run_s = 0;  // (the attempts before are not continued)
    x.heard_at = 0;
    x.executor = nullptr;  // a retry is a new Slurm job, not the old one re-attached
  });
  pending_.insert(Key{-r->priority, r->seq, r->id});
  publish_state(*r);  // before a worker can take it, as in submit
  lock.unlock();
  cv_.notify_all();
  log_state(*r, "retried");
  return {Status::kOk, *r};
}

JobQueue::Result JobQueue::delete_files(const std::string& id) {
  std::unique_lock<std::mutex> lock(mu_);  // a retry of the same job waits
  auto rec = store_.get(id);
  if (!rec) return {Status::kNotFound, {}};
  if (!is_terminal(rec->state) || running_.count(id)) return {Status::kConflict, *rec};
  std::error_code ec;
  fs::remove_all(job_dir(id), ec);
  auto r = store_.modify(id, [](JobRecord& x) { x.files_deleted = true; });
  lock.unlock();
  log_state(*r, "files deleted");
  return {Status::kOk, *r};
}

size_t JobQueue::prune(double keep_days, size_t keep_jobs) {
  std::vector<JobRecord> ended;
  for (JobRecord& r : store_.all())
    if (is_terminal(r.state)) ended.push_back(std::move(r));
  std::sort(ended.begin(), ended.end(), [](const JobRecord& a, const JobRecord& b) {
    return a.finished_at > b.finished_at;  // newest first
  });
  const double cutoff = now_unix() - keep_days * 86400.0;
  size_t removed = 0;
  for (size_t k = 0; k < ended.size(); ++k) {
    const JobRecord& r = ended[k];
    const bool too_old = keep_days > 0 && r.finished_at > 0 && r.finished_at < cutoff;
    const bool too_many = keep_jobs > 0 && k >= keep_jobs;
    if (!too_old && !too_many) continue;
    std::lock_guard<std::mutex> lock(mu_);
    auto now = store_.get(r.id);  // retried since the list was taken: keep it
    if (!now || !is_terminal(now->state) || running_.count(r.id)) continue;
    try {
      if (!store_.remove(r.id)) continue;
    } catch (const StorageError& e) {
      std::fprintf(stderr, "demd: retention: cannot remove job %s: %s\n", r.id.c_str(), e.what());
      break;
    }
    std::error_code ec;
    fs::remove_all(job_dir(r.id), ec);
    ++removed;
  }
  if (removed)
    std::fprintf(stderr, "demd: retention removed %zu ended job%s\n", removed, removed == 1 ? "" : "s");
  return removed;
}

size_t JobQueue::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return pending_.size();
}

size_t JobQueue::running() const {
  std::lock_guard<std::mutex> lock(mu_);
  return running_.size();
}

double JobQueue::running_particle_steps_per_s() const {
  std::lock_guard<std::mutex> lock(mu_);
  double s = 0;
  for (const auto& [id, run] : running_) s += run->particle_steps_per_s;
  return s;
}

void JobQueue::worker_loop() {
  for (;;) {
    std::string id;
    std::shared_ptr<Running> run;
    {
      std::unique_lock<std::mutex> lock(mu_);
      // while the data folder takes no writes no job starts (it would fail on its first file);
      // the storage monitor's next check lets them go again
      auto can_start = [&] {
        return !pending_.empty() && (!config_.storage || config_.storage->get().ok);
      };
      while (!stopping_ && !can_start()) cv_.wait_for(lock, std::chrono::milliseconds(250));
      if (stopping_) return;
      id = std::get<2>(*pending_.begin());
      pending_.erase(pending_.begin());
      run = std::make_shared<Running>();
      run->started = std::chrono::steady_clock::now();
      running_[id] = run;
    }
    run_one(id, run);
    {
      std::lock_guard<std::mutex> lock(mu_);
      running_.erase(id);
    }
    done_cv_.notify_all();
  }
}

void JobQueue::run_one(const std::string& id, std::shared_ptr<Running> run) {
  auto rec = store_.modify(id, [](JobRecord& x) {
    x.state = JobState::kRunning;
    x.started_at = now_unix();
    x.heard_at = x.started_at;
    x.finished_at = 0;
  });
  if (!rec) return;
  // a job requeued before it wrote a checkpoint (or whose checkpoint was removed) starts over
  std::error_code ec;
  const bool has_checkpoint = fs::exists(fs::path(job_dir(id)) / "checkpoint.bin", ec);
  // a job whose run the executor still holds (a Slurm job) is followed again, not rerun
  const bool held = config_.goes_first && config_.goes_first(*rec);
  log_state(*rec, !rec->resume ? ""
                  : held       ? "following its run on the executor again"
                  : has_checkpoint ? "resuming from its checkpoint"
                                   : "starting over: no checkpoint was written");
  publish_state(*rec);

  api::RunOptions opts;
  opts.out_dir = job_dir(id);
  opts.threads = std::max(1, config_.threads_per_job);
  opts.resume = rec->resume;
  opts.checkpoint_interval_s = config_.checkpoint_interval_s;
  opts.cancel = &run->cancel;
  opts.packing = config_.packing;
  opts.prepared_dir = config_.prepared_dir;
  opts.prepared_max_bytes = config_.prepared_max_bytes;
  opts.job_id = id;

  auto last_persist = std::chrono::steady_clock::now();
  api::RunCallbacks cb;
  // Both callbacks run on this worker thread (the runner's thread).
  cb.on_progress = [&](const json& p) {
    auto now = std::chrono::steady_clock::now();
    bool persist = std::chrono::duration<double>(now - last_persist).count() >=
                   config_.progress_persist_s;
    if (persist) last_persist = now;
    double ps = p.value("particle_steps_per_s", 0.0);
    {
      std::lock_guard<std::mutex> lock(mu_);
      run->particle_steps_per_s = ps;
    }
    try {
      store_.modify(
          id,
          [&](JobRecord& x) {
            x.progress = p.value("progress", x.progress);
            x.phase = p.value("phase", x.phase);
            x.step = p.value("step", x.step);
            x.u_over_h = p.value("u_over_h", x.u_over_h);
            x.eta_s = p.value("eta_s", x.eta_s);
            x.particle_steps_per_s = ps;
            x.heard_at = now_unix();
            // the scene's latest figures: K for the earth pressure, the axial strain and the
            // principal stresses [Pa] for an element test (SceneDriver::add_progress)
            for (const char* k : {"K", "contacts", "settled_packing", "axial_strain", "sigma_1", "sigma_3"})
              if (p.contains(k)) x.latest[k] = p[k];
          },
          persist);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "demd: job %s: cannot record progress: %s\n", id.c_str(), e.what());
    }
    bus_.publish("progress", id, p);
  };
  cb.on_frame = [&](const json& f) { bus_.publish("frame", id, f); };

  api::RunResult result;
  try {
    result = run_(rec->job, opts, cb);
  } catch (const std::exception& e) {
    result.status = api::RunResult::Status::kFailed;
    result.error = std::string("internal error: ") + e.what();
  } catch (...) {
    result.status = api::RunResult::Status::kFailed;
    result.error = "internal error";
  }

  StopReason reason;
  {
    std::lock_guard<std::mutex> lock(mu_);
    reason = run->reason;
  }
  using S = api::RunResult::Status;
  JobState final_state;
  std::string error;
  bool requeue = false;
  if (result.status == S::kSucceeded) {
    final_state = JobState::kSucceeded;
  } else if (reason == StopReason::kShutdown) {
    final_state = JobState::kQueued;  // daemon shutdown: resume at next start
    requeue = true;
  } else if (reason == StopReason::kTimeout) {
    final_state = JobState::kFailed;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "the job ran longer than the daemon's limit of %g s (demd --job-timeout-s); "
                  "reduce the job's size or raise the limit",
                  config_.job_timeout_s);
    error = buf;
  } else if (result.status == S::kCancelled || reason == StopReason::kUser) {
    final_state = JobState::kCancelled;
  } else {
    final_state = JobState::kFailed;
    error = result.error.empty() ? "the run failed without a message" : result.error;
    if (config_.storage) {
      // the run's own message names the file it could not write; this says why
      const Storage st = config_.storage->get();
      const std::uint64_t free = free_bytes(config_.data_dir);
      if (!st.ok) error += " (" + st.why + ")";
      else if (free < st.min_free_bytes) error += " (" + disk_full_message(free, st.min_free_bytes) + ")";
    }
  }
  auto done = store_.modify(id, [&](JobRecord& x) {
    x.state = final_state;
    x.particle_steps_per_s = 0;
    if (requeue) {
      x.resume = true;
      x.attempts += 1;
      if (x.started_at > 0) x.earlier_run_s += std::max(0.0, now_unix() - x.started_at);
    } else {
      x.finished_at = now_unix();
      x.error = error;
      if (!result.summary.is_null()) x.summary = result.summary;
      if (final_state == JobState::kSucceeded) x.progress = 1;
    }
  });
  if (done) {
    log_state(*done, requeue ? "stopped by daemon shutdown, will resume" : error);
    publish_state(*done);
  }
}

void JobQueue::watchdog_loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stopping_) {
    cv_.wait_for(lock, std::chrono::milliseconds(200));
    if (config_.job_timeout_s <= 0) continue;
    auto now = std::chrono::steady_clock::now();
    for (auto& [id, run] : running_) {
      if (run->reason == StopReason::kNone &&
          std::chrono::duration<double>(now - run->started).count() > config_.job_timeout_s) {
        run->reason = StopReason::kTimeout;
        run->cancel = true;
      }
    }
  }
}

}  // namespace server
