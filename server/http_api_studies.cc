// http_api_studies.cc: the studies' routes of the HTTP API (/api/v1/studies...): a study's
// members expanded (study_spec.h) and validated as jobs, created in one transaction, and its
// state, table and aggregates (study_aggregate.h) read from the store and the members' series;
// the table's CSV and HDF5 exports (study_export.h).
//
// Threads: as http_api.h: every handler may run on any number of HTTP threads at once; each
// reads the store through its own locked calls; the members' curves are cached under one lock
// (read_curve).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "api/file_io.h"
#include "server/http_api.h"
#include "server/study_aggregate.h"
#include "server/study_export.h"
#include "server/study_spec.h"

namespace server {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr size_t kMaxListedProblems = 200;
constexpr int kDefaultCurvePoints = 101;

const JobState kStates[] = {JobState::kQueued, JobState::kRunning, JobState::kSucceeded,
                            JobState::kFailed, JobState::kCancelled};

// The units of a scene's fields by pointer (the job schema's table, api/job_schema.h).
std::map<std::string, std::string> field_units(const std::string& scene) {
  static const json catalog = api::scenes_catalog();
  std::map<std::string, std::string> out;
  for (const auto& s : catalog.value("scenes", json::array())) {
    if (s.value("name", "") != scene) continue;
    for (const auto& f : s.value("fields", json::array())) {
      if (f.contains("pointer") && f.contains("unit") && f["unit"].is_string())
        out[f["pointer"].get<std::string>()] = f["unit"].get<std::string>();
    }
  }
  return out;
}

// counts by state ("missing": members whose job is gone, removed by retention) and the study's
// state: "queued" while no member has started, "running" until every member has ended, then
// "succeeded" when all succeeded, "failed" when one failed, else "cancelled"
struct Progress {
  json counts;
  std::string state;
};

Progress progress_of(const std::vector<std::optional<JobState>>& states) {
  std::map<JobState, size_t> n;
  size_t missing = 0;
  for (const auto& s : states) {
    if (s) ++n[*s];
    else ++missing;
  }
  Progress p;
  p.counts = json::object();
  for (JobState st : kStates) p.counts[to_string(st)] = n[st];
  p.counts["missing"] = missing;
  p.counts["total"] = states.size();
  const size_t ended = n[JobState::kSucceeded] + n[JobState::kFailed] + n[JobState::kCancelled] + missing;
  if (n[JobState::kQueued] == states.size()) p.state = "queued";
  else if (ended < states.size()) p.state = "running";
  else if (n[JobState::kSucceeded] == states.size()) p.state = "succeeded";
  else if (n[JobState::kFailed] > 0) p.state = "failed";
  else p.state = "cancelled";
  return p;
}

// The study without its members, table or aggregates (what the list shows).
json study_brief(const StudyRecord& s, const JobStore& store) {
  const Progress p = progress_of(store.states(s.members));
  return {{"id", s.id},
          {"name", s.name.empty() ? json(nullptr) : json(s.name)},
          {"state", p.state},
          {"counts", p.counts},
          {"priority", s.priority},
          {"created_at", iso8601(s.created_at)},
          {"varied", s.varied},
          {"replica_pointer", s.replica_pointer.empty() ? json(nullptr) : json(s.replica_pointer)}};
}

// A succeeded member's K(u/h) from its series.json (columns "u_over_h" and "K": the
// earth_pressure scene's), or nothing.
std::optional<study::Curve> parse_curve(const std::string& path) {
  std::string text;
  if (!api::read_file(path, &text)) return std::nullopt;
  const json s = json::parse(text, nullptr, false);
  if (!s.is_object() || !s["columns"].is_array() || !s["rows"].is_array()) return std::nullopt;
  const auto& cols = s["columns"];
  const auto iu = std::find(cols.begin(), cols.end(), "u_over_h");
  const auto ik = std::find(cols.begin(), cols.end(), "K");
  if (iu == cols.end() || ik == cols.end()) return std::nullopt;
  const size_t cu = static_cast<size_t>(iu - cols.begin()), ck = static_cast<size_t>(ik - cols.begin());
  std::vector<double> x, y;
  for (const auto& row : s["rows"]) {
    if (!row.is_array() || row.size() <= std::max(cu, ck) || !row[cu].is_number() || !row[ck].is_number())
      continue;
    x.push_back(row[cu].get<double>());
    y.push_back(row[ck].get<double>());
  }
  study::Curve c = study::monotone_curve(x, y);
  if (c.x.size() < 2) return std::nullopt;
  return c;
}

// The curves read so far, by series file, its size and its modification time: a study's GET
// reads each member's series once, not at every poll (a retried member writes a new file).
// Shared by every Api of the process; emptied when it holds kMaxCachedCurves.
constexpr size_t kMaxCachedCurves = 4096;

std::optional<study::Curve> read_curve(const std::string& dir) {
  static std::mutex mu;
  static std::map<std::string, std::pair<std::string, std::optional<study::Curve>>> cache;
  const std::string path = (fs::path(dir) / "series.json").string();
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) return std::nullopt;
  const auto mtime = fs::last_write_time(path, ec);
  if (ec) return std::nullopt;
  const std::string stamp = std::to_string(size) + ":" + std::to_string(mtime.time_since_epoch().count());
  {
    std::lock_guard<std::mutex> lock(mu);
    auto it = cache.find(path);
    if (it != cache.end() && it->second.first == stamp) return it->second.second;
  }
  std::optional<study::Curve> c = parse_curve(path);
  std::lock_guard<std::mutex> lock(mu);
  if (cache.size() >= kMaxCachedCurves) cache.clear();
  cache[path] = {stamp, c};
  return c;
}

struct Members {
  std::vector<study::MemberData> data;
  json list = json::array();  // the members as the study shows them
  std::string scene;          // the first member's scene, for the units
};

Members read_members(const StudyRecord& s, const JobStore& store, const JobQueue& queue,
                     bool curves) {
  Members out;
  for (size_t k = 0; k < s.members.size(); ++k) {
    const StudyMember& m = s.members[k];
    const auto rec = store.get(m.job_id);
    study::MemberData d;
    d.index = static_cast<int>(k);
    d.job_id = m.job_id;
    d.varied = m.varied;
    json item{{"index", k}, {"job_id", m.job_id}, {"varied", m.varied}};
    if (rec) {
      d.state = to_string(rec->state);
      d.summary = rec->summary;
      if (out.scene.empty()) out.scene = rec->job.value("scene", "");
      if (curves && rec->state == JobState::kSucceeded && !rec->files_deleted)
        d.curve = read_curve(queue.job_dir(rec->id));
      item["state"] = d.state;
      item["progress"] = rec->progress;
      item["u_over_h"] = rec->u_over_h;
      item["error"] = rec->error.empty() ? json(nullptr) : json(rec->error);
    } else {
      item["state"] = nullptr;  // removed by retention (demd --keep-days / --keep-jobs)
    }
    out.list.push_back(std::move(item));
    out.data.push_back(std::move(d));
  }
  return out;
}

study::Table table_of(const StudyRecord& s, const Members& m) {
  return study::build_table(s.varied, field_units(m.scene), m.data);
}

json problems_json(const std::vector<StudyProblem>& probs) {
  json a = json::array();
  for (size_t i = 0; i < probs.size() && i < kMaxListedProblems; ++i) a.push_back(probs[i].to_json());
  return a;
}

}  // namespace

void publish_study_event(const JobStore& store, EventBus& bus, const JobRecord& r) {
  if (r.study_id.empty()) return;
  const auto states = store.study_states(r.study_id);  // a study of 1000 is not copied per event
  if (!states) return;
  const Progress p = progress_of(*states);
  bus.publish("study", r.study_id,
              {{"study_id", r.study_id}, {"state", p.state}, {"counts", p.counts},
               {"member", r.id}, {"member_state", to_string(r.state)}});
}

HttpResponse Api::submit_study(const HttpRequest& req, const RouteMatch&) {
  json body;
  if (HttpResponse refusal; !read_json_body(req, &body, &refusal)) return refusal;
  if (HttpResponse refusal; !storage_ok(&refusal)) return refusal;
  std::vector<StudyProblem> probs;
  bool too_large = false;
  StudyPlan plan = expand_study(body, config_.max_study_members, &probs, &too_large);
  if (too_large) {
    char n[32];
    std::snprintf(n, sizeof n, "%.0f", study_member_count(body));
    return problem(422, "study-too-large", "Study Too Large",
                   std::string("the study has ") + n + " members (grid x overrides x replicas); "
                   "this daemon accepts at most " + std::to_string(config_.max_study_members) +
                       " per study (demd --max-study-members)");
  }
  // every member validated as POST /api/v1/jobs validates a job, before any is accepted
  std::vector<json> normalized(plan.members.size());
  std::vector<int> bad_members;
  if (probs.empty()) {
    for (size_t k = 0; k < plan.members.size(); ++k) {
      bool limits = false;
      // a member's "slurm" block is checked as POST /api/v1/jobs checks a job's, and kept
      json slurm_block;
      auto errs = take_slurm_block(&plan.members[k].job, &slurm_block);
      if (errs.empty()) {
        errs = job_problems(plan.members[k].job, &normalized[k], &limits);
        if (errs.empty() && !slurm_block.is_null()) normalized[k]["slurm"] = slurm_block;
      }
      for (const auto& e : errs)
        probs.push_back({static_cast<int>(k), plan.members[k].given, e.pointer, e.message});
      if (!errs.empty()) bad_members.push_back(static_cast<int>(k));
    }
  }
  if (!probs.empty()) {
    std::string detail = "the study has " + std::to_string(probs.size()) +
                         (probs.size() == 1 ? " problem" : " problems");
    if (!bad_members.empty())
      detail += " in " + std::to_string(bad_members.size()) + " of its " +
                std::to_string(plan.members.size()) + " members";
    if (probs.size() > kMaxListedProblems) detail += " (the first " + std::to_string(kMaxListedProblems) + " listed)";
    return problem(422, "invalid-study", "Invalid Study", detail + "; no member was queued",
                   problems_json(probs));
  }
  StudyRecord rec;
  rec.name = plan.name;
  rec.priority = plan.priority;
  rec.varied = plan.varied;
  rec.replica_pointer = plan.replica_pointer;
  rec.spec = body;
  for (size_t k = 0; k < plan.members.size(); ++k) {
    StudyMember m;
    // each varied value as the member runs with it (the normalised job's), so that a member an
    // override leaves at the base's value shows that value too
    for (const auto& p : plan.varied) {
      const json::json_pointer jp(p);
      m.varied[p] = normalized[k].contains(jp) ? normalized[k][jp]
                    : plan.members[k].given.contains(p) ? plan.members[k].given[p] : json(nullptr);
    }
    if (normalized[k].contains("priority")) normalized[k]["priority"] = plan.priority;
    rec.members.push_back(std::move(m));
  }
  auto res = queue_.submit_study(rec, normalized);
  switch (res.status) {
    case JobQueue::Status::kOk: {
      json j = study_brief(res.study, store_);
      j["members"] = read_members(res.study, store_, queue_, false).list;
      HttpResponse r = json_response(201, j);
      r.headers.emplace_back("Location", "/api/v1/studies/" + res.study.id);
      return r;
    }
    case JobQueue::Status::kFull: {
      HttpResponse r = problem(503, "queue-full", "Queue Full",
                               "the study's " + std::to_string(normalized.size()) +
                                   " members do not fit in the queue (" + std::to_string(queue_.queued()) +
                                   " jobs wait, its limit is " + std::to_string(queue_.config().max_queue) +
                                   ", demd --max-queue); nothing was queued, retry later");
      r.headers.emplace_back("Retry-After", "5");
      return r;
    }
    case JobQueue::Status::kStorage:
      return problem(507, "insufficient-storage", "Insufficient Storage",
                     "the study could not be stored: " + res.error +
                         "; nothing was queued, submit again once there is space");
    default:
      return problem(503, "shutting-down", "Service Unavailable", "the daemon is stopping");
  }
}

HttpResponse Api::list_studies(const HttpRequest& req, const RouteMatch&) {
  long long limit = 50, cursor = 0;
  if (HttpResponse refusal; !page_params(req, &limit, &cursor, &refusal)) return refusal;
  bool more = false;
  const auto recs = store_.list_studies(cursor, static_cast<size_t>(limit), &more);
  json out = json::array();
  for (const auto& s : recs) out.push_back(study_brief(s, store_));
  return json_response(200, {{"studies", out},
                             {"next_cursor", more && !recs.empty() ? json(std::to_string(recs.back().seq))
                                                                   : json(nullptr)}});
}

// ?table=false leaves out the table and the aggregates (what a progress display needs);
// ?points=N sets the u/h points of the aggregated K curves (2..2000, default 101).
HttpResponse Api::get_study(const HttpRequest& req, const RouteMatch& m) {
  const StudyRecord& s = *m.study;
  const bool table = req.param("table") != "false" && req.param("table") != "0";
  long long points = kDefaultCurvePoints;
  if (req.has_param("points") && (!parse_ll(req.param("points"), &points) || points < 2 || points > 2000)) {
    return problem(400, "bad-parameter", "Bad Request", "bad points",
                   json::array({{{"parameter", "points"},
                                 {"message", "an integer from 2 to 2000 (default 101)"}}}));
  }
  Members mem = read_members(s, store_, queue_, table);
  json j = study_brief(s, store_);
  j["members"] = mem.list;
  j["spec"] = s.spec;
  if (table) {
    j["table"] = table_of(s, mem).to_json();
    j["aggregates"] = study::aggregate(s.varied, s.replica_pointer, mem.data, static_cast<int>(points));
  }
  return json_response(200, j);
}

// Cancels every member that has not ended: queued ones at once, running ones through their
// flag; waits up to cancel_wait for the running ones to stop (202 when some have not).
HttpResponse Api::cancel_study(const HttpRequest&, const RouteMatch& m) {
  const StudyRecord& s = *m.study;
  size_t changed = 0;
  {
    JobStore::Batch batch(store_);  // one wait for the disk for all the members' records
    for (const auto& mem : s.members) {
      auto res = queue_.cancel(mem.job_id, std::chrono::milliseconds(0));
      if (res.status == JobQueue::Status::kOk) ++changed;
    }
  }
  if (changed == 0) {
    return problem(409, "study-terminal", "Conflict",
                   "every member of study " + s.id + " has already ended; nothing to cancel");
  }
  auto running = [&] {
    for (const auto& st : store_.states(s.members)) {
      if (st == JobState::kRunning) return true;
    }
    return false;
  };
  const auto until = std::chrono::steady_clock::now() + config_.cancel_wait;
  while (running() && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  json j = study_brief(s, store_);
  j["members"] = read_members(s, store_, queue_, false).list;
  j["changed"] = changed;
  return json_response(running() ? 202 : 200, j);
}

// Requeues every failed or cancelled member (as POST /jobs/{id}/retry each).
HttpResponse Api::retry_study(const HttpRequest&, const RouteMatch& m) {
  const StudyRecord& s = *m.study;
  if (HttpResponse refusal; !storage_ok(&refusal)) return refusal;
  size_t changed = 0;
  JobStore::Batch batch(store_);  // one wait for the disk for all the members' records
  for (const auto& mem : s.members) {
    auto res = queue_.retry(mem.job_id);
    if (res.status == JobQueue::Status::kOk) ++changed;
    else if (res.status == JobQueue::Status::kFull || res.status == JobQueue::Status::kStopping) {
      HttpResponse r = problem(503, res.status == JobQueue::Status::kFull ? "queue-full" : "shutting-down",
                               "Service Unavailable",
                               std::to_string(changed) + " members were requeued before " +
                                   (res.status == JobQueue::Status::kFull
                                        ? "the queue reached its limit of " +
                                              std::to_string(queue_.config().max_queue) +
                                              " waiting jobs (demd --max-queue); retry the study later for the rest"
                                        : std::string("the daemon began to stop")));
      r.headers.emplace_back("Retry-After", "5");
      return r;
    }
  }
  if (changed == 0) {
    return problem(409, "study-not-retryable", "Conflict",
                   "no member of study " + s.id + " is failed or cancelled; nothing to retry");
  }
  json j = study_brief(s, store_);
  j["members"] = read_members(s, store_, queue_, false).list;
  j["changed"] = changed;
  return json_response(200, j);
}

HttpResponse Api::study_table_csv(const HttpRequest&, const RouteMatch& m) {
  const StudyRecord& s = *m.study;
  HttpResponse r;
  r.content_type = "text/csv; charset=utf-8";
  r.body = study::table_csv(table_of(s, read_members(s, store_, queue_, false)));
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"study-" + s.id + "-table.csv\"");
  return r;
}

HttpResponse Api::study_table_h5(const HttpRequest&, const RouteMatch& m) {
  const StudyRecord& s = *m.study;
  HttpResponse r;
  r.content_type = "application/x-hdf5";
  r.body = study::table_h5(table_of(s, read_members(s, store_, queue_, false)), s.id, s.name);
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"study-" + s.id + "-table.h5\"");
  return r;
}

}  // namespace server
