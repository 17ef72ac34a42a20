#include "server/http_api.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "api/file_io.h"
#include "api/job_schema.h"
#include "server/openapi.h"
#include "server/slurm_executor.h"

namespace server {

using nlohmann::json;
namespace fs = std::filesystem;

bool CaseInsensitiveLess::operator()(const std::string& a, const std::string& b) const {
  return std::lexicographical_compare(a.begin(), a.end(), b.begin(), b.end(), [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) < std::tolower(static_cast<unsigned char>(y));
  });
}

std::string HttpRequest::header(const std::string& name) const {
  auto it = headers.find(name);
  return it == headers.end() ? "" : it->second;
}

std::string HttpRequest::param(const std::string& name) const {
  auto it = query.find(name);
  return it == query.end() ? "" : it->second;
}

bool HttpRequest::has_param(const std::string& name) const { return query.count(name) > 0; }

json HttpResponse::json() const { return json::parse(body, nullptr, false); }

std::string HttpResponse::header(const std::string& name) const {
  CaseInsensitiveLess less;
  for (const auto& [k, v] : headers) {
    if (!less(k, name) && !less(name, k)) return v;
  }
  return "";
}

HttpResponse problem(int status, const std::string& type, const std::string& title,
                     const std::string& detail, json errors) {
  HttpResponse res;
  res.status = status;
  res.content_type = "application/problem+json";
  json j{{"type", type.empty() ? "about:blank" : "urn:demd:problem:" + type},
         {"title", title},
         {"status", status},
         {"detail", detail}};
  if (!errors.is_null()) j["errors"] = std::move(errors);
  res.body = safe_dump(j);
  return res;
}

HttpResponse queue_full(std::size_t max_queue) {
  HttpResponse r = problem(503, "queue-full", "Queue Full",
                           "the queue already holds its limit of " + std::to_string(max_queue) +
                               " waiting jobs (demd --max-queue); retry later");
  r.headers.emplace_back("Retry-After", "5");
  return r;
}

HttpResponse json_response(int status, const json& j) {
  HttpResponse res;
  res.status = status;
  res.body = safe_dump(j);
  return res;
}

bool parse_ll(const std::string& s, long long* out) {
  if (s.empty() || s.size() > 18) return false;
  for (char c : s) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  }
  *out = std::stoll(s);
  return true;
}

bool page_params(const HttpRequest& req, long long* limit, long long* cursor,
                 HttpResponse* refusal) {
  *limit = 50;
  *cursor = 0;
  if (req.has_param("limit")) {
    if (!parse_ll(req.param("limit"), limit) || *limit < 1 || *limit > 500) {
      *refusal = problem(400, "bad-parameter", "Bad Request", "bad limit",
                         json::array({{{"parameter", "limit"},
                                       {"message", "an integer from 1 to 500 (default 50)"}}}));
      return false;
    }
  }
  if (req.has_param("cursor") && !req.param("cursor").empty()) {
    if (!parse_ll(req.param("cursor"), cursor) || *cursor < 1) {
      *refusal = problem(400, "bad-parameter", "Bad Request", "bad cursor",
                         json::array({{{"parameter", "cursor"},
                                       {"message", "pass the next_cursor of the previous page"}}}));
      return false;
    }
  }
  return true;
}

namespace {

HttpResponse not_found(const std::string& detail) {
  return problem(404, "", "Not Found", detail);
}

HttpResponse method_not_allowed(const std::string& allow) {
  HttpResponse r = problem(405, "", "Method Not Allowed", "allowed methods: " + allow);
  r.headers.emplace_back("Allow", allow);
  return r;
}

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> seg;
  std::string cur;
  for (char c : path) {
    if (c == '/') {
      if (!cur.empty()) seg.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) seg.push_back(cur);
  return seg;
}

bool constant_time_equal(const std::string& a, const std::string& b) {
  if (a.size() != b.size()) return false;
  unsigned char d = 0;
  for (size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

json errors_json(const std::vector<api::FieldError>& errs) {
  json a = json::array();
  for (const auto& e : errs) a.push_back({{"pointer", e.pointer}, {"message", e.message}});
  return a;
}


std::string content_type_for(const fs::path& p) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"}, {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},   {".json", "application/json"},
      {".svg", "image/svg+xml"},             {".png", "image/png"},
      {".jpg", "image/jpeg"},                {".jpeg", "image/jpeg"},
      {".gif", "image/gif"},                 {".ico", "image/x-icon"},
      {".wasm", "application/wasm"},         {".txt", "text/plain; charset=utf-8"},
      {".map", "application/json"},          {".woff2", "font/woff2"},
      {".woff", "font/woff"},                {".webmanifest", "application/manifest+json"},
      {".h5", "application/x-hdf5"},         {".xdmf", "application/xml"},
  };
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  auto it = types.find(ext);
  return it == types.end() ? "application/octet-stream" : it->second;
}

const char* kFieldNames[] = {"rotation", "void_ratio", "particles", "contacts", "vortices"};

}  // namespace

Api::Api(ApiConfig config, JobStore& store, JobQueue& queue, EventBus& bus)
    : config_(std::move(config)), store_(store), queue_(queue), bus_(bus), started_at_(now_unix()) {
  if (!config_.packing.upload_dir.empty()) {
    packings_ = std::make_unique<PackingStore>(config_.packing.upload_dir,
                                               config_.packing.max_bytes,
                                               config_.limits.max_particles);
  }
}

HttpResponse Api::handle(const HttpRequest& req) {
  ++requests_total_;
  try {
    std::vector<std::string> seg = split_path(req.path);
    if (HttpResponse refusal; !cross_site_ok(req, &refusal)) return refusal;
    if (!seg.empty() && seg[0] == "api") {
      if (!config_.token.empty()) {
        std::string auth = req.header("Authorization");
        const std::string prefix = "Bearer ";
        bool ok = auth.size() > prefix.size() && auth.compare(0, prefix.size(), prefix) == 0 &&
                  constant_time_equal(auth.substr(prefix.size()), config_.token);
        if (!ok) {
          HttpResponse r = problem(401, "unauthorized", "Unauthorized",
                                   auth.empty() ? "this daemon needs an \"Authorization: Bearer "
                                                  "TOKEN\" header (the token is in its --token-file)"
                                                : "the bearer token is not valid");
          r.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"demd\"");
          return r;
        }
      }
      if (seg.size() < 2 || seg[1] != "v1") {
        return not_found("unknown API version; this daemon serves /api/v1");
      }
      return route_api(req, seg);
    }
    return static_file(req);
  } catch (const std::exception& e) {
    return problem(500, "", "Internal Server Error", e.what());
  }
}

namespace {

// The host part of a Host header or an origin's authority: "[::1]:8080" -> "::1", "a:1" -> "a".
std::string host_name(std::string h) {
  std::transform(h.begin(), h.end(), h.begin(), [](unsigned char c) { return std::tolower(c); });
  if (!h.empty() && h.front() == '[') {
    auto close = h.find(']');
    return close == std::string::npos ? h : h.substr(1, close - 1);
  }
  auto colon = h.rfind(':');
  return colon == std::string::npos ? h : h.substr(0, colon);
}

// A Content-Type header's media type: lower case, without parameters ("; charset=...").
std::string media_type(const HttpRequest& req) {
  std::string t = req.header("Content-Type");
  t = t.substr(0, t.find(';'));
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  while (!t.empty() && t.back() == ' ') t.pop_back();
  return t;
}

bool is_json_type(const std::string& t) {
  return t == "application/json" ||
         (t.rfind("application/", 0) == 0 && t.size() > 5 && t.compare(t.size() - 5, 5, "+json") == 0);
}

}  // namespace

// DNS rebinding and cross-site requests (a page in the user's browser that posts to the
// daemon): the Host must name this daemon when allowed_hosts is set, and a write that a browser
// sends from another origin (Origin or Sec-Fetch-Site says so) is refused. Clients that are not
// browsers send neither header and are not affected.
bool Api::cross_site_ok(const HttpRequest& req, HttpResponse* refusal) const {
  auto allowed = [this](const std::string& name) {
    return std::find(config_.allowed_hosts.begin(), config_.allowed_hosts.end(), name) !=
           config_.allowed_hosts.end();
  };
  if (!config_.allowed_hosts.empty()) {
    // no Host at all is no browser's request (each sends one); an HTTP/1.0 tool may omit it
    const std::string host = host_name(req.header("Host"));
    if (!host.empty() && !allowed(host)) {
      *refusal = problem(421, "wrong-host", "Misdirected Request",
                         "this daemon answers to the host names it listens on (demd --allow-host "
                         "adds one); the request named \"" + host.substr(0, 100) + "\"");
      return false;
    }
  }
  const std::string& m = req.method;
  if (m == "GET" || m == "HEAD" || m == "OPTIONS") return true;
  const std::string origin = req.header("Origin");
  if (!origin.empty()) {
    // "scheme://host[:port]"; "null" (a sandboxed page or a file) is foreign too
    auto sep = origin.find("://");
    const std::string name = sep == std::string::npos ? "" : host_name(origin.substr(sep + 3));
    const bool same = !name.empty() && (config_.allowed_hosts.empty()
                                            ? name == host_name(req.header("Host"))
                                            : allowed(name));
    if (!same) {
      *refusal = problem(403, "cross-origin", "Forbidden",
                         "a request from the page at " + origin.substr(0, 100) +
                             " may not change this daemon; use the console it serves");
      return false;
    }
  }
  if (req.header("Sec-Fetch-Site") == "cross-site") {
    *refusal = problem(403, "cross-origin", "Forbidden",
                       "a cross-site request may not change this daemon");
    return false;
  }
  return true;
}

// 507 while the data folder takes no writes (storage_status.h): nothing new is accepted that
// could not be kept.
bool Api::storage_ok(HttpResponse* refusal) const {
  if (!config_.storage) return true;
  const Storage st = config_.storage->get();
  if (st.ok) return true;
  *refusal = problem(507, "insufficient-storage", "Insufficient Storage",
                     st.why + "; the daemon takes new jobs again once there is space");
  return false;
}

const std::vector<Api::Route>& Api::routes() {
  using N = Route::Needs;
  static const std::vector<Route> kRoutes = {
      {"GET", "/api/v1/jobs", N::kNothing, &Api::list_jobs},
      {"POST", "/api/v1/jobs", N::kNothing, &Api::submit},
      {"GET", "/api/v1/jobs/{id}", N::kJob, &Api::get_job},
      {"DELETE", "/api/v1/jobs/{id}", N::kJob, &Api::cancel_job},
      {"DELETE", "/api/v1/jobs/{id}/files", N::kJob, &Api::delete_job_files},
      {"POST", "/api/v1/jobs/{id}/retry", N::kJob, &Api::retry_job},
      {"GET", "/api/v1/jobs/{id}/series", N::kJob, &Api::job_series},
      {"GET", "/api/v1/jobs/{id}/frames", N::kJob, &Api::job_frames},
      {"GET", "/api/v1/jobs/{id}/fields/{name}", N::kJob, &Api::job_field},
      {"GET", "/api/v1/jobs/{id}/result", N::kJob, &Api::job_result},
      {"GET", "/api/v1/jobs/{id}/events", N::kJob, &Api::job_events},
      {"GET", "/api/v1/events", N::kNothing, &Api::all_events},
      {"GET", "/api/v1/studies", N::kNothing, &Api::list_studies},
      {"POST", "/api/v1/studies", N::kNothing, &Api::submit_study},
      {"GET", "/api/v1/studies/{id}", N::kStudy, &Api::get_study},
      {"DELETE", "/api/v1/studies/{id}", N::kStudy, &Api::cancel_study},
      {"POST", "/api/v1/studies/{id}/retry", N::kStudy, &Api::retry_study},
      {"GET", "/api/v1/studies/{id}/table.csv", N::kStudy, &Api::study_table_csv},
      {"GET", "/api/v1/studies/{id}/table.h5", N::kStudy, &Api::study_table_h5},
      {"GET", "/api/v1/packings", N::kUploads, &Api::list_packings},
      {"POST", "/api/v1/packings", N::kUploads, &Api::upload_packing},
      {"GET", "/api/v1/packings/{id}", N::kUpload, &Api::get_packing},
      {"DELETE", "/api/v1/packings/{id}", N::kUpload, &Api::delete_packing},
      {"GET", "/api/v1/packings/{id}/csv", N::kUpload, &Api::packing_csv},
      {"GET", "/api/v1/scenes", N::kNothing, &Api::scenes},
      {"GET", "/api/v1/health", N::kNothing, &Api::health},
      {"GET", "/api/v1/metrics", N::kNothing, &Api::metrics_text},
      {"GET", "/api/v1/openapi.json", N::kNothing, &Api::openapi},
  };
  return kRoutes;
}

namespace {

// The path's segments against a pattern's; {name} segments go into *params.
bool match_pattern(const std::string& pattern, const std::vector<std::string>& seg,
                   std::map<std::string, std::string>* params) {
  const std::vector<std::string> pat = split_path(pattern);
  if (pat.size() != seg.size()) return false;
  std::map<std::string, std::string> found;
  for (size_t i = 0; i < pat.size(); ++i) {
    const std::string& p = pat[i];
    if (p.size() > 2 && p.front() == '{' && p.back() == '}') {
      found[p.substr(1, p.size() - 2)] = seg[i];
    } else if (p != seg[i]) {
      return false;
    }
  }
  *params = std::move(found);
  return true;
}

}  // namespace

// The job or the packing upload a path names, looked up before the method is: a missing one is
// a 404 whatever the method.
bool Api::resolve(Route::Needs needs, RouteMatch* m, HttpResponse* refusal) const {
  switch (needs) {
    case Route::Needs::kNothing:
      return true;
    case Route::Needs::kJob: {
      const std::string& id = m->param("id");
      m->job = store_.get(id);
      if (!m->job) *refusal = not_found("no job with id " + id);
      return m->job.has_value();
    }
    case Route::Needs::kStudy: {
      const std::string& id = m->param("id");
      m->study = store_.get_study(id);
      if (!m->study) *refusal = not_found("no study with id " + id);
      return m->study.has_value();
    }
    case Route::Needs::kUploads:
    case Route::Needs::kUpload:
      if (!packings_) {
        *refusal = not_found("this daemon takes no packing uploads");
        return false;
      }
      if (needs == Route::Needs::kUploads) return true;
      m->upload_id = m->param("id");
      if (m->upload_id.rfind("upload:", 0) == 0) m->upload_id = m->upload_id.substr(7);
      m->upload = packings_->info(m->upload_id);
      if (!m->upload) *refusal = not_found("no packing upload " + m->param("id"));
      return m->upload.has_value();
  }
  return true;
}

HttpResponse Api::route_api(const HttpRequest& req, const std::vector<std::string>& seg) {
  const std::string method = req.method == "HEAD" ? "GET" : req.method;
  const Route* first = nullptr;  // the first row whose pattern matches the path
  const Route* chosen = nullptr;
  std::vector<std::string> methods;  // of the rows that match the path, in table order
  RouteMatch match;
  for (const Route& r : routes()) {
    std::map<std::string, std::string> params;
    if (!match_pattern(r.pattern, seg, &params)) continue;
    if (!first) {
      first = &r;
      match.params = std::move(params);
    }
    if (!chosen && method == r.method) chosen = &r;
    if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) {
      methods.push_back(r.method);
    }
  }
  if (!first) return not_found("no such route: " + req.path);
  if (HttpResponse refusal; !resolve(first->needs, &match, &refusal)) return refusal;
  if (!chosen) {
    std::string allow;
    for (const std::string& x : methods) allow += (allow.empty() ? "" : ", ") + x;
    return method_not_allowed(allow);
  }
  return (this->*(chosen->handler))(req, match);
}

HttpResponse Api::health(const HttpRequest&, const RouteMatch&) {
  json h = {{"status", "ok"},
            {"uptime_s", now_unix() - started_at_},
            {"queued", queue_.queued()},
            {"running", queue_.running()},
            {"workers", queue_.config().workers}};
  if (config_.storage) {
    const Storage st = config_.storage->get();
    h["storage"] = {{"ok", st.ok}, {"free_bytes", st.free_bytes}, {"data_bytes", st.data_bytes},
                    {"min_free_bytes", st.min_free_bytes}, {"disk_full", st.disk_full},
                    {"read_only", st.read_only}, {"unsaved_records", st.unsaved}};
    if (!st.ok) {
      h["status"] = "degraded";
      h["storage"]["detail"] = st.why;
    }
  }
  return json_response(200, h);
}

HttpResponse Api::metrics_text(const HttpRequest&, const RouteMatch&) { return metrics(); }

HttpResponse Api::scenes(const HttpRequest&, const RouteMatch&) {
  return json_response(200, api::scenes_catalog());
}

HttpResponse Api::openapi(const HttpRequest&, const RouteMatch&) {
  HttpResponse res;
  res.body = openapi_text();
  return res;
}

HttpResponse Api::all_events(const HttpRequest& req, const RouteMatch&) { return events(req, ""); }

HttpResponse Api::job_events(const HttpRequest& req, const RouteMatch& m) {
  return events(req, m.job->id);
}

HttpResponse Api::get_job(const HttpRequest&, const RouteMatch& m) {
  return json_response(200, m.job->to_api_json());
}

HttpResponse Api::cancel_job(const HttpRequest&, const RouteMatch& m) {
  const std::string& id = m.job->id;
  auto res = queue_.cancel(id, config_.cancel_wait);
  if (res.status == JobQueue::Status::kNotFound) return not_found("no job with id " + id);
  if (res.status == JobQueue::Status::kConflict) {
    return problem(409, "job-terminal", "Conflict",
                   "job " + id + " is already " + to_string(res.record.state) +
                       "; only queued or running jobs can be cancelled");
  }
  // Still running when the wait ran out: the cancellation is under way.
  return json_response(res.record.state == JobState::kRunning ? 202 : 200, res.record.to_api_json());
}

HttpResponse Api::retry_job(const HttpRequest&, const RouteMatch& m) {
  const std::string& id = m.job->id;
  if (HttpResponse refusal; !storage_ok(&refusal)) return refusal;
  auto res = queue_.retry(id);
  switch (res.status) {
    case JobQueue::Status::kOk:
      return json_response(200, res.record.to_api_json());
    case JobQueue::Status::kNotFound:
      return not_found("no job with id " + id);
    case JobQueue::Status::kConflict:
      return problem(409, "job-not-retryable", "Conflict",
                     "job " + id + " is " + to_string(res.record.state) +
                         "; only failed or cancelled jobs can be retried");
    case JobQueue::Status::kFull:
      return queue_full(queue_.config().max_queue);
    default:
      return problem(503, "shutting-down", "Service Unavailable", "the daemon is stopping");
  }
}

HttpResponse Api::delete_job_files(const HttpRequest&, const RouteMatch& m) {
  const std::string& id = m.job->id;
  auto res = queue_.delete_files(id);
  if (res.status == JobQueue::Status::kNotFound) return not_found("no job with id " + id);
  if (res.status == JobQueue::Status::kConflict) {
    return problem(409, "job-not-terminal", "Conflict",
                   "job " + id + " is " + to_string(res.record.state) +
                       "; only an ended job's files can be deleted (cancel it first)");
  }
  return json_response(200, res.record.to_api_json());
}

bool Api::read_json_body(const HttpRequest& req, json* body, HttpResponse* refusal) const {
  // A JSON body only: a cross-site form or a fetch without a preflight can send text/plain,
  // urlencoded or multipart, never application/json.
  if (!is_json_type(media_type(req))) {
    *refusal = problem(415, "unsupported-media-type", "Unsupported Media Type",
                       "a job or study is sent as \"Content-Type: application/json\"");
    return false;
  }
  if (req.body.size() > config_.max_body) {
    *refusal = problem(413, "body-too-large", "Payload Too Large",
                       "the request body has " + std::to_string(req.body.size()) +
                           " bytes; this daemon accepts at most " + std::to_string(config_.max_body) +
                           " bytes (demd --max-body)");
    return false;
  }
  // Nesting depth, counted outside strings: nlohmann's copy and dump recurse, so a body of
  // 100000 nested [ would overflow a thread's stack. No valid job nests deeper than 4.
  {
    int depth = 0, max_depth = 0;
    bool in_str = false, esc = false;
    for (char c : req.body) {
      if (in_str) {
        if (esc) esc = false;
        else if (c == '\\') esc = true;
        else if (c == '"') in_str = false;
      } else if (c == '"') {
        in_str = true;
      } else if (c == '[' || c == '{') {
        max_depth = std::max(max_depth, ++depth);
      } else if (c == ']' || c == '}') {
        --depth;
      }
    }
    if (max_depth > 64) {
      *refusal = problem(400, "malformed-json", "Bad Request",
                         "the request body nests arrays or objects " + std::to_string(max_depth) +
                             " deep; this daemon accepts at most 64 levels");
      return false;
    }
  }
  *body = json::parse(req.body, nullptr, false);
  if (body->is_discarded()) {
    std::string detail;
    try {
      json ignored = json::parse(req.body);
      (void)ignored;
    } catch (const std::exception& e) {
      detail = e.what();
    }
    *refusal = problem(400, "malformed-json", "Bad Request",
                       "the request body is not valid JSON: " + detail);
    return false;
  }
  return true;
}

std::vector<api::FieldError> Api::take_slurm_block(json* job, json* block) const {
  *block = json();
  if (!job->is_object() || !job->contains("slurm")) return {};
  std::vector<api::FieldError> errs =
      config_.slurm_options
          ? check_slurm_block((*job)["slurm"])
          : std::vector<api::FieldError>{{"/slurm", "this daemon runs jobs on its own worker "
                                                    "threads (demd --executor local); a slurm "
                                                    "block needs demd --executor slurm"}};
  if (errs.empty()) {
    *block = (*job)["slurm"];
    job->erase("slurm");
  }
  return errs;
}

std::vector<api::FieldError> Api::job_problems(const json& job, json* normalized,
                                               bool* limits) const {
  *limits = false;
  std::vector<api::FieldError> errs;
  try {
    errs = api::validate_job(job);
    if (!errs.empty()) return errs;
    *normalized = api::normalize_job(job);
    errs = api::check_limits(*normalized, config_.limits);
    if (!errs.empty()) {
      *limits = true;
      return errs;
    }
    // the file a job names must be one this daemon lets a job read (packing_source.h)
    const json& params = normalized->at("params");
    const auto pk = params.find("packing");
    if (pk != params.end() && pk->is_string() && !pk->get<std::string>().empty()) {
      std::string perr = api::resolve_packing(pk->get<std::string>(), config_.packing, nullptr);
      if (!perr.empty()) errs.push_back({"/params/packing", perr});
    }
  } catch (const std::exception& e) {
    errs.push_back({"", e.what()});
  }
  return errs;
}

HttpResponse Api::submit(const HttpRequest& req, const RouteMatch&) {
  json body;
  if (HttpResponse refusal; !read_json_body(req, &body, &refusal)) return refusal;
  if (!body.is_object()) {
    return problem(422, "invalid-job", "Invalid Job", "the job has 1 problem",
                   json::array({{{"pointer", ""}, {"message", "a job must be a JSON object"}}}));
  }
  if (HttpResponse refusal; !storage_ok(&refusal)) return refusal;
  std::string key = req.header("Idempotency-Key");
  if (key.size() > 200) {
    return problem(400, "bad-idempotency-key", "Bad Request",
                   "the Idempotency-Key header may have at most 200 characters");
  }
  // "priority" is the daemon's field, not the engine's: take it off before validation.
  json job = body;
  int priority = 0;
  if (job.contains("priority")) {
    const json& p = job["priority"];
    if (!p.is_number_integer() || p.get<long long>() < -1000 || p.get<long long>() > 1000) {
      return problem(422, "invalid-job", "Invalid Job", "the job has 1 problem",
                     json::array({{{"pointer", "/priority"},
                                   {"message", "priority must be an integer from -1000 to 1000 "
                                               "(higher runs first; default 0)"}}}));
    }
    priority = p.get<int>();
    job.erase("priority");
  }
  json slurm_block;
  if (std::vector<api::FieldError> serrs = take_slurm_block(&job, &slurm_block); !serrs.empty())
    return problem(422, "invalid-job", "Invalid Job",
                   "the job has " + std::to_string(serrs.size()) +
                       (serrs.size() == 1 ? " problem" : " problems"),
                   errors_json(serrs));
  json normalized;
  bool limits = false;
  std::vector<api::FieldError> errs = job_problems(job, &normalized, &limits);
  if (limits) {
    return problem(422, "limits-exceeded", "Job Exceeds Limits",
                   "the job exceeds this daemon's limits (demd --max-particles; max steps " +
                       std::to_string(config_.limits.max_steps) + ")",
                   errors_json(errs));
  }
  if (!errs.empty()) {
    return problem(422, "invalid-job", "Invalid Job",
                   "the job has " + std::to_string(errs.size()) +
                       (errs.size() == 1 ? " problem" : " problems"),
                   errors_json(errs));
  }
  if (!slurm_block.is_null()) normalized["slurm"] = slurm_block;  // the executor reads it
  if (normalized.is_object() && (normalized.contains("priority") || body.contains("priority"))) {
    normalized["priority"] = priority;  // the normalised job shows the priority it runs with
  }
  auto res = queue_.submit(normalized, priority, key, api::fnv1a_hex(body.dump()));
  switch (res.status) {
    case JobQueue::Status::kOk: {
      HttpResponse r = json_response(201, res.record.to_api_json());
      r.headers.emplace_back("Location", "/api/v1/jobs/" + res.record.id);
      return r;
    }
    case JobQueue::Status::kExisting: {
      HttpResponse r = json_response(200, res.record.to_api_json());
      r.headers.emplace_back("Location", "/api/v1/jobs/" + res.record.id);
      return r;
    }
    case JobQueue::Status::kConflict:
      return problem(409, "idempotency-key-reused", "Conflict",
                     "the Idempotency-Key was already used for job " + res.record.id +
                         " with a different body");
    case JobQueue::Status::kFull:
      return queue_full(queue_.config().max_queue);
    case JobQueue::Status::kStorage:
      return problem(507, "insufficient-storage", "Insufficient Storage",
                     "the job could not be stored: " + res.record.error +
                         "; nothing was queued, submit again once there is space");
    default:
      return problem(503, "shutting-down", "Service Unavailable", "the daemon is stopping");
  }
}

HttpResponse Api::list_packings(const HttpRequest&, const RouteMatch&) {
  return json_response(200, {{"packings", packings_->list()}});
}

// A CSV (text/csv): a header x,y,z,r, then one grain per line.
HttpResponse Api::upload_packing(const HttpRequest& req, const RouteMatch&) {
  if (media_type(req) != "text/csv") {
    return problem(415, "unsupported-media-type", "Unsupported Media Type",
                   "a packing is uploaded as \"Content-Type: text/csv\" (a header x,y,z,r, "
                   "then one grain per line, metres)");
  }
  if (HttpResponse refusal; !storage_ok(&refusal)) return refusal;
  PackingStore::Saved s = packings_->save(req.body);
  if (s.status >= 400) {
    static const std::map<int, std::pair<const char*, const char*>> kinds = {
        {409, {"packing-hash-conflict", "Conflict"}},
        {413, {"body-too-large", "Payload Too Large"}},
        {422, {"invalid-packing", "Invalid Packing"}},
        {507, {"insufficient-storage", "Insufficient Storage"}}};
    auto k = kinds.at(s.status);
    return problem(s.status, k.first, k.second, s.error);
  }
  HttpResponse r = json_response(s.status, s.info);
  r.headers.emplace_back("Location", "/api/v1/packings/" + s.info.value("id", "").substr(7));
  return r;
}

// The {id} of the packing routes may carry the "upload:" prefix a job names an upload by.
HttpResponse Api::get_packing(const HttpRequest&, const RouteMatch& m) {
  return json_response(200, *m.upload);
}

HttpResponse Api::delete_packing(const HttpRequest&, const RouteMatch& m) {
  packings_->remove(m.upload_id);
  HttpResponse r;
  r.status = 204;
  r.content_type = "";
  return r;
}

HttpResponse Api::packing_csv(const HttpRequest&, const RouteMatch& m) {
  HttpResponse r;
  r.content_type = "text/csv";
  r.file_path = packings_->csv_path(m.upload_id);
  return r;
}

HttpResponse Api::list_jobs(const HttpRequest& req, const RouteMatch&) {
  std::optional<JobState> state;
  if (req.has_param("state")) {
    state = parse_state(req.param("state"));
    if (!state) {
      return problem(400, "bad-parameter", "Bad Request", "unknown state filter",
                     json::array({{{"parameter", "state"},
                                   {"message", "one of queued, running, succeeded, failed, "
                                               "cancelled"}}}));
    }
  }
  long long limit = 50, cursor = 0;
  if (HttpResponse refusal; !page_params(req, &limit, &cursor, &refusal)) return refusal;
  // ?tag=T: jobs carrying the tag T; ?q=S: jobs whose name, one of whose tags or whose id
  // contains S (ASCII letters compared without case)
  const std::string tag = req.param("tag"), q = req.param("q");
  if (tag.size() > 40 || q.size() > 200) {
    return problem(400, "bad-parameter", "Bad Request", "filter too long",
                   json::array({{{"parameter", tag.size() > 40 ? "tag" : "q"},
                                 {"message", tag.size() > 40 ? "a tag has at most 40 characters"
                                                             : "at most 200 characters"}}}));
  }
  auto lower = [](std::string s) {
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  const std::string ql = lower(q);
  std::function<bool(const JobRecord&)> match;
  if (!tag.empty() || !ql.empty()) {
    match = [&](const JobRecord& r) {
      const json* tags = r.job.is_object() && r.job.contains("tags") ? &r.job["tags"] : nullptr;
      const bool has_tags = tags && tags->is_array();
      if (!tag.empty() && !(has_tags && std::find(tags->begin(), tags->end(), json(tag)) != tags->end()))
        return false;
      if (ql.empty()) return true;
      if (lower(r.id).find(ql) != std::string::npos) return true;
      if (r.job.is_object() && r.job.contains("name") && r.job["name"].is_string() &&
          lower(r.job["name"].get<std::string>()).find(ql) != std::string::npos)
        return true;
      if (has_tags)
        for (const json& t : *tags)
          if (t.is_string() && lower(t.get<std::string>()).find(ql) != std::string::npos) return true;
      return false;
    };
  }
  bool more = false;
  auto recs = store_.list(state, cursor, static_cast<size_t>(limit), &more, match);
  json jobs = json::array();
  for (const auto& r : recs) jobs.push_back(r.to_api_json());
  json out{{"jobs", jobs},
           {"next_cursor", more && !recs.empty() ? json(std::to_string(recs.back().seq))
                                                 : json(nullptr)}};
  return json_response(200, out);
}

namespace {

HttpResponse files_gone(const JobRecord& r) {
  return problem(410, "files-deleted", "Gone",
                 "job " + r.id + "'s files were deleted; its record and summary remain");
}

}  // namespace

// series.json or frames/index.json of a job's folder
HttpResponse Api::job_json_file(const JobRecord& r, const std::string& what) {
  if (r.files_deleted) return files_gone(r);
  fs::path dir = queue_.job_dir(r.id);
  fs::path p = what == "series" ? dir / "series.json" : dir / "frames" / "index.json";
  if (!fs::is_regular_file(p)) {
    return not_found("job " + r.id + " has no " + what + " yet (state " + to_string(r.state) + ")");
  }
  HttpResponse res;
  res.file_path = p.string();
  return res;
}

HttpResponse Api::job_series(const HttpRequest&, const RouteMatch& m) {
  return job_json_file(*m.job, "series");
}

HttpResponse Api::job_frames(const HttpRequest&, const RouteMatch& m) {
  return job_json_file(*m.job, "frames");
}

HttpResponse Api::job_result(const HttpRequest& req, const RouteMatch& m) {
  const JobRecord& r = *m.job;
  if (r.files_deleted) return files_gone(r);
  fs::path dir = queue_.job_dir(r.id);
  std::string format = req.has_param("format") ? req.param("format") : "h5";
  if (format != "h5" && format != "hdf5" && format != "xdmf") {
    return problem(400, "bad-parameter", "Bad Request", "unknown result format",
                   json::array({{{"parameter", "format"}, {"message", "h5 (default) or xdmf"}}}));
  }
  fs::path p = dir / (format == "xdmf" ? "result.xdmf" : "result.h5");
  if (r.state != JobState::kSucceeded || !fs::is_regular_file(p)) {
    return not_found("job " + r.id + " has no result (state " + to_string(r.state) +
                     "); results exist once a job has succeeded");
  }
  HttpResponse res;
  res.file_path = p.string();
  res.content_type = content_type_for(p);
  res.headers.emplace_back("Content-Disposition", "attachment; filename=\"" + r.id + "-" +
                                                      p.filename().string() + "\"");
  return res;
}

// fields/{name}?frame=latest|N
HttpResponse Api::job_field(const HttpRequest& req, const RouteMatch& m) {
  const JobRecord& r = *m.job;
  if (r.files_deleted) return files_gone(r);
  fs::path dir = queue_.job_dir(r.id);
  const std::string& name = m.param("name");
  if (std::find(std::begin(kFieldNames), std::end(kFieldNames), name) == std::end(kFieldNames)) {
    return not_found("unknown field \"" + name +
                     "\"; fields are rotation, void_ratio, particles, contacts, vortices");
  }
  std::string frame_s = req.has_param("frame") ? req.param("frame") : "latest";
  long long frame = -1;
  if (frame_s != "latest" && !parse_ll(frame_s, &frame)) {
    return problem(400, "bad-parameter", "Bad Request", "bad frame",
                   json::array({{{"parameter", "frame"},
                                 {"message", "\"latest\" or a frame number from frames/index"}}}));
  }
  std::string index_text;
  json index;
  if (api::read_file((dir / "frames" / "index.json").string(), &index_text)) {
    index = json::parse(index_text, nullptr, false);
  }
  if (!index.is_array() || index.empty()) {
    return not_found("job " + r.id + " has written no frames yet (state " + to_string(r.state) + ")");
  }
  bool found = false;
  long long latest = -1;
  for (const auto& e : index) {
    if (!e.is_object() || !e.contains("frame") || !e["frame"].is_number_integer()) continue;
    long long f = e["frame"].get<long long>();
    latest = std::max(latest, f);
    if (f == frame) found = true;
  }
  if (frame_s == "latest") {
    frame = latest;
    found = latest >= 0;
  }
  if (!found) return not_found("job " + r.id + " has no frame " + frame_s);
  char num[32];
  std::snprintf(num, sizeof num, "%06lld", frame);
  fs::path p = dir / "frames" / num / (name + ".json");
  if (!fs::is_regular_file(p)) {
    return not_found("frame " + std::to_string(frame) + " of job " + r.id + " has no " + name);
  }
  HttpResponse res;
  res.file_path = p.string();
  res.headers.emplace_back("X-Demd-Frame", std::to_string(frame));
  return res;
}

HttpResponse Api::events(const HttpRequest& req, const std::string& job_id) {
  std::string last = req.header("Last-Event-ID");
  if (last.empty()) last = req.param("last_event_id");
  long long last_id = 0;
  bool has_last = !last.empty();
  if (has_last && !parse_ll(last, &last_id)) {
    return problem(400, "bad-parameter", "Bad Request",
                   "Last-Event-ID must be the id of an event this daemon sent");
  }
  // A stream holds one of the HTTP server's threads while it lasts: past max_streams a client
  // is told to come back, so that health, submissions and downloads keep their threads. The
  // slot is held by the response (freed when the server drops it, streamed or not).
  struct Slot {
    std::atomic<int>& n;
    explicit Slot(std::atomic<int>& c) : n(c) {}
    ~Slot() { --n; }
  };
  if (open_streams_.fetch_add(1) >= config_.max_streams) {
    --open_streams_;
    HttpResponse r = problem(503, "too-many-streams", "Service Unavailable",
                             "this daemon serves at most " + std::to_string(config_.max_streams) +
                                 " event streams at once (demd --max-streams); retry later, or "
                                 "poll GET /api/v1/jobs/ID");
    r.headers.emplace_back("Retry-After", "5");
    return r;
  }
  auto slot = std::make_shared<Slot>(open_streams_);
  HttpResponse res;
  res.content_type = "text/event-stream";
  res.headers.emplace_back("Cache-Control", "no-cache");
  res.headers.emplace_back("X-Accel-Buffering", "no");
  res.stream = [this, slot, job_id, has_last, last_id](StreamSink& sink) {
    run_stream(sink, job_id, has_last, last_id);
  };
  return res;
}

void Api::run_stream(StreamSink& sink, std::string job_id, bool has_last_id, long long last_id) {
  const bool per_job = !job_id.empty();
  long long cursor;
  std::vector<Event> replay;
  if (per_job) {
    auto rec = store_.get(job_id);
    if (!rec) return;
    const bool terminal = is_terminal(rec->state);
    // Without Last-Event-ID a job's stream replays what the ring still holds of that job.
    cursor = has_last_id ? last_id : 0;
    replay = bus_.since(cursor, job_id);
    bool has_end = false;
    for (const auto& e : replay) {
      if (e.type == "state" && is_terminal(parse_state(e.data.value("state", "")).value_or(JobState::kQueued))) {
        has_end = true;
      }
    }
    // The worker records a job's end in the store before it publishes the last event
    // (job_queue.cc): a stream opened in between, for a job that ended under 2 s ago, waits a
    // moment for that event rather than ending without its id. Older ends are not waited for.
    const bool just_ended = terminal && now_unix() - rec->finished_at < 2.0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
    while (just_ended && !has_end && !bus_.closed() && std::chrono::steady_clock::now() < until) {
      const long long after = replay.empty() ? cursor : replay.back().id;
      for (const auto& e : bus_.wait_after(after, job_id, std::chrono::milliseconds(50))) {
        replay.push_back(e);
        if (e.type == "state" && is_terminal(parse_state(e.data.value("state", "")).value_or(JobState::kQueued)))
          has_end = true;
      }
    }
    if (terminal && !has_end) {
      // The job ended before the replayed range: send its final state (without an id, so
      // the client's Last-Event-ID stays where it was) and end the stream.
      if (!sink.write("retry: 2000\n\n")) return;
      for (const auto& e : replay) {
        if (!sink.write(format_sse(e))) return;
      }
      json data = rec->to_api_json();
      data.erase("job");
      data["job_id"] = job_id;
      sink.write("event: state\ndata: " + safe_dump(data) + "\n\n");
      return;
    }
  } else {
    cursor = has_last_id ? last_id : bus_.last_id();
    replay = bus_.since(cursor);
  }
  if (!sink.write("retry: 2000\n\n")) return;
  auto last_write = std::chrono::steady_clock::now();
  // The ring keeps the last events only: a client whose cursor fell behind its start (asked to
  // replay from too far back, or too slow to read a burst) is told which events it missed, in a
  // "gap" event, so it can reload what it shows (GET /api/v1/jobs) instead of missing them
  // silently. Ids are consecutive: the client lost the events from its cursor up to the newest
  // one the ring dropped (a cursor from before this daemon's first event, "0" included, loses
  // only what this daemon dropped).
  bool real_cursor = has_last_id || !per_job;  // a per-job stream from the start has cursor 0
  auto report_gap = [&]() -> bool {  // false: stop the stream
    const long long dropped = bus_.dropped_through();
    if (!real_cursor || cursor >= dropped) return true;
    const long long missed = dropped - std::max(cursor, bus_.first_id() - 1);
    json gap = {{"after", cursor}, {"next", dropped + 1}, {"missed", missed},
                {"detail", "the daemon keeps only its latest events; reload the jobs you show"}};
    if (!sink.write("event: gap\ndata: " + safe_dump(gap) + "\n\n")) return false;
    cursor = dropped;
    return true;
  };
  if (!report_gap()) return;
  if (has_last_id) replay = bus_.since(cursor, job_id);
  auto send = [&](const std::vector<Event>& evs) -> bool {  // false: stop the stream
    for (const auto& e : evs) {
      if (!sink.write(format_sse(e))) return false;
      cursor = e.id;
      real_cursor = true;
      last_write = std::chrono::steady_clock::now();
      if (per_job && e.type == "state" &&
          is_terminal(parse_state(e.data.value("state", "")).value_or(JobState::kQueued))) {
        return false;
      }
    }
    return true;
  };
  if (!send(replay)) return;
  const auto poll = std::min<std::chrono::milliseconds>(config_.sse_keepalive,
                                                        std::chrono::milliseconds(500));
  while (sink.alive() && !bus_.closed()) {
    if (!report_gap()) return;
    auto evs = bus_.wait_after(cursor, job_id, poll);
    if (!evs.empty()) {
      if (!send(evs)) return;
    } else if (std::chrono::steady_clock::now() - last_write >= config_.sse_keepalive) {
      if (!sink.write(": keep-alive\n\n")) return;
      last_write = std::chrono::steady_clock::now();
    }
  }
}

HttpResponse Api::metrics() {
  std::ostringstream o;
  auto counts = store_.count_by_state();
  o << "# HELP demd_queue_depth Jobs waiting to run.\n# TYPE demd_queue_depth gauge\n"
    << "demd_queue_depth " << queue_.queued() << "\n";
  o << "# HELP demd_queue_capacity Most jobs that may wait (--max-queue).\n"
       "# TYPE demd_queue_capacity gauge\n"
    << "demd_queue_capacity " << queue_.config().max_queue << "\n";
  o << "# HELP demd_workers Worker threads.\n# TYPE demd_workers gauge\n"
    << "demd_workers " << queue_.config().workers << "\n";
  o << "# HELP demd_jobs Jobs by state.\n# TYPE demd_jobs gauge\n";
  for (const auto& [st, n] : counts) o << "demd_jobs{state=\"" << to_string(st) << "\"} " << n << "\n";
  o << "# HELP demd_particle_steps_per_second Particle-steps per second of the running jobs.\n"
       "# TYPE demd_particle_steps_per_second gauge\n"
    << "demd_particle_steps_per_second " << queue_.running_particle_steps_per_s() << "\n";
  o << "# HELP demd_http_requests_total HTTP requests received.\n"
       "# TYPE demd_http_requests_total counter\n"
    << "demd_http_requests_total " << requests_total_.load() << "\n";
  o << "# HELP demd_event_streams Open Server-Sent Events streams.\n"
       "# TYPE demd_event_streams gauge\n"
    << "demd_event_streams " << open_streams_.load() << "\n";
  if (config_.storage) {
    const Storage st = config_.storage->get();
    o << "# HELP demd_disk_free_bytes Free space of the data folder's file system.\n"
         "# TYPE demd_disk_free_bytes gauge\n"
      << "demd_disk_free_bytes " << st.free_bytes << "\n";
    o << "# HELP demd_data_bytes Bytes of files under the data folder.\n"
         "# TYPE demd_data_bytes gauge\n"
      << "demd_data_bytes " << st.data_bytes << "\n";
    o << "# HELP demd_storage_ok 1 while the data folder takes writes.\n"
         "# TYPE demd_storage_ok gauge\n"
      << "demd_storage_ok " << (st.ok ? 1 : 0) << "\n";
  }
  HttpResponse res;
  res.content_type = "text/plain; version=0.0.4; charset=utf-8";
  res.body = o.str();
  return res;
}

HttpResponse Api::static_file(const HttpRequest& req) {
  if (req.method != "GET" && req.method != "HEAD") return method_not_allowed("GET");
  if (config_.web_dir.empty()) return not_found("this daemon serves no web files");
  std::string rel = req.path;
  if (rel.empty() || rel == "/") rel = "/index.html";
  if (rel.find('\0') != std::string::npos || rel.find('\\') != std::string::npos) {
    return problem(400, "bad-path", "Bad Request", "the path has characters that are not allowed");
  }
  for (const auto& s : split_path(rel)) {
    if (s == "..") return problem(400, "bad-path", "Bad Request", "\"..\" is not allowed in paths");
  }
  std::error_code ec;
  fs::path base = fs::canonical(config_.web_dir, ec);
  if (ec) return not_found("the web folder is missing");
  fs::path full = fs::weakly_canonical(base / rel.substr(1), ec);
  if (ec) return not_found("no such file: " + req.path);
  std::string b = base.string() + "/";
  std::string f = full.string();
  if (f.compare(0, b.size(), b) != 0) return not_found("no such file: " + req.path);
  if (fs::is_directory(full, ec)) full /= "index.html";
  if (!fs::is_regular_file(full, ec)) return not_found("no such file: " + req.path);
  HttpResponse res;
  res.file_path = full.string();
  res.content_type = content_type_for(full);
  return res;
}

}  // namespace server
