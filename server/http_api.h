// http_api.h: the daemon's HTTP API (/api/v1/...) and static web files, as plain functions from
// a request struct to a response struct, so that every route can be tested without sockets.
// daemon.cc adapts these structs to cpp-httplib.
//
// Threads: Api::handle() may be called from any number of HTTP threads at once. A response's
// `stream` function runs on the HTTP thread that serves it, until the stream ends.
#pragma once
#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/job_schema.h"
#include "api/packing_source.h"
#include "server/event_bus.h"
#include "server/job_queue.h"
#include "server/job_store.h"
#include "server/packing_store.h"
#include "server/storage_status.h"

namespace server {

struct CaseInsensitiveLess {
  bool operator()(const std::string& a, const std::string& b) const;
};

struct HttpRequest {
  std::string method = "GET";
  std::string path = "/";                          // decoded, without the query
  std::multimap<std::string, std::string> query;   // decoded query parameters
  std::map<std::string, std::string, CaseInsensitiveLess> headers;
  std::string body;
  std::string remote;                              // "ip:port", for the log

  std::string header(const std::string& name) const;
  std::string param(const std::string& name) const;  // first value, "" when absent
  bool has_param(const std::string& name) const;
};

// Where a stream writes: write() returns false once the client is gone; alive() is false when the
// stream should stop (client gone or daemon stopping).
struct StreamSink {
  std::function<bool(const std::string&)> write;
  std::function<bool()> alive;
};

struct HttpResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string file_path;                           // when set: send this file as the body
  std::function<void(StreamSink&)> stream;         // when set: a chunked stream (SSE)

  nlohmann::json json() const;                     // the body parsed (null when it is not JSON)
  std::string header(const std::string& name) const;
};

// An RFC 9457 problem: {"type", "title", "status", "detail"[, "errors": [...]]}.
HttpResponse problem(int status, const std::string& type, const std::string& title,
                     const std::string& detail, nlohmann::json errors = nullptr);

// A JSON body with this status.
HttpResponse json_response(int status, const nlohmann::json& j);
// 503 for a full queue (submit and retry), stating the limit (demd --max-queue).
HttpResponse queue_full(std::size_t max_queue);
// A decimal integer without a sign, of at most 18 digits.
bool parse_ll(const std::string& s, long long* out);
// A listing's ?limit= (1..500, default 50) and ?cursor= (a next_cursor; 0 when absent); 400
// otherwise.
bool page_params(const HttpRequest& req, long long* limit, long long* cursor, HttpResponse* refusal);

// Publishes a "study" event (the study's state and counts of its members by state) when `r` is
// a member of a study; the daemon calls it on every state change of a job (QueueConfig::on_state).
void publish_study_event(const JobStore& store, EventBus& bus, const JobRecord& r);

struct ApiConfig {
  std::string web_dir;              // static files served at / (empty: none)
  std::string token;                // when non-empty every /api call needs "Bearer TOKEN"
  size_t max_body = 1 << 20;        // bytes
  size_t max_study_members = 1000;  // most member jobs one study may have (422 above)
  api::JobLimits limits;
  std::chrono::milliseconds sse_keepalive{10000};
  std::chrono::milliseconds cancel_wait{3000};  // DELETE waits this long for a running job
  // Which files a job's params.packing may name (api/packing_source.h): never a path as given;
  // uploads when upload_dir is set (the packing routes serve them), earlier jobs' results when
  // jobs_dir is, paths inside import_dir when it is.
  api::PackingAccess packing = api::PackingAccess::none();
  int max_streams = 32;             // event streams open at once; more get 503
  const StorageStatus* storage = nullptr;  // when set and not ok: new work gets 507
  // Host names a request's Host header may carry (lower case, no port; empty: any). The daemon
  // sets the loopback names when it listens on a loopback address, against DNS rebinding.
  std::vector<std::string> allowed_hosts;
  // Whether a job may carry a "slurm" block of per-job sbatch options (demd --executor slurm;
  // server/slurm_executor.h checks it). Without it such a job gets 422.
  bool slurm_options = false;
};

// What a route's path named: its {parameters}, and the job or packing upload they resolve to.
struct RouteMatch {
  std::map<std::string, std::string> params;  // "{id}" in the pattern -> params["id"]
  std::optional<JobRecord> job;               // for Route::Needs::kJob
  std::string upload_id;                      // for Route::Needs::kUpload: {id} less "upload:"
  std::optional<nlohmann::json> upload;       // that upload's metadata
  std::optional<StudyRecord> study;           // for Route::Needs::kStudy
  const std::string& param(const std::string& name) const { return params.at(name); }
};

class Api {
 public:
  // One row per method and path of /api/v1 (docs/api.md's "Routes" table lists the same rows,
  // and server/openapi.json describes each: tests/server/openapi_test.cc fails on a row that
  // the document lacks).
  // A pattern's segments are literals or {name} parameters, each matching one segment. GET rows
  // answer HEAD too. A path that some row matches, asked with a method none of its rows has,
  // gets 405 with the Allow header listing those rows' methods in table order.
  struct Route {
    // What the path must name before the method is looked at (404 otherwise); the rows of one
    // path need the same.
    enum class Needs { kNothing, kJob, kUploads, kUpload, kStudy };
    const char* method;
    const char* pattern;
    Needs needs;
    HttpResponse (Api::*handler)(const HttpRequest& req, const RouteMatch& m);
  };
  static const std::vector<Route>& routes();

  Api(ApiConfig config, JobStore& store, JobQueue& queue, EventBus& bus);

  HttpResponse handle(const HttpRequest& req);

  unsigned long long requests_total() const { return requests_total_; }
  int open_streams() const { return open_streams_; }

 private:
  HttpResponse route_api(const HttpRequest& req, const std::vector<std::string>& seg);
  bool resolve(Route::Needs needs, RouteMatch* m, HttpResponse* refusal) const;
  bool cross_site_ok(const HttpRequest& req, HttpResponse* refusal) const;
  bool storage_ok(HttpResponse* refusal) const;
  // the routes' handlers
  HttpResponse health(const HttpRequest& req, const RouteMatch& m);
  HttpResponse metrics_text(const HttpRequest& req, const RouteMatch& m);
  HttpResponse scenes(const HttpRequest& req, const RouteMatch& m);
  HttpResponse openapi(const HttpRequest& req, const RouteMatch& m);
  HttpResponse all_events(const HttpRequest& req, const RouteMatch& m);
  HttpResponse submit(const HttpRequest& req, const RouteMatch& m);
  HttpResponse list_jobs(const HttpRequest& req, const RouteMatch& m);
  HttpResponse get_job(const HttpRequest& req, const RouteMatch& m);
  HttpResponse cancel_job(const HttpRequest& req, const RouteMatch& m);
  HttpResponse retry_job(const HttpRequest& req, const RouteMatch& m);
  HttpResponse delete_job_files(const HttpRequest& req, const RouteMatch& m);
  HttpResponse job_events(const HttpRequest& req, const RouteMatch& m);
  HttpResponse job_series(const HttpRequest& req, const RouteMatch& m);
  HttpResponse job_frames(const HttpRequest& req, const RouteMatch& m);
  HttpResponse job_result(const HttpRequest& req, const RouteMatch& m);
  HttpResponse job_field(const HttpRequest& req, const RouteMatch& m);
  HttpResponse list_packings(const HttpRequest& req, const RouteMatch& m);
  HttpResponse upload_packing(const HttpRequest& req, const RouteMatch& m);
  HttpResponse get_packing(const HttpRequest& req, const RouteMatch& m);
  HttpResponse packing_csv(const HttpRequest& req, const RouteMatch& m);
  HttpResponse delete_packing(const HttpRequest& req, const RouteMatch& m);
  // the studies' routes (http_api_studies.cc)
  HttpResponse submit_study(const HttpRequest& req, const RouteMatch& m);
  HttpResponse list_studies(const HttpRequest& req, const RouteMatch& m);
  HttpResponse get_study(const HttpRequest& req, const RouteMatch& m);
  HttpResponse cancel_study(const HttpRequest& req, const RouteMatch& m);
  HttpResponse retry_study(const HttpRequest& req, const RouteMatch& m);
  HttpResponse study_table_csv(const HttpRequest& req, const RouteMatch& m);
  HttpResponse study_table_h5(const HttpRequest& req, const RouteMatch& m);

  // A request's JSON body (415, 413, 400 for nesting or malformed JSON otherwise).
  bool read_json_body(const HttpRequest& req, nlohmann::json* body, HttpResponse* refusal) const;
  // A job's problems (its "priority" taken off): the schema's, then the daemon's limits (with
  // *limits set), then a params.packing this daemon does not let a job read. *normalized is the
  // normalised job when there are none.
  std::vector<api::FieldError> job_problems(const nlohmann::json& job, nlohmann::json* normalized,
                                            bool* limits) const;
  // A job's "slurm" block (per-job sbatch options, the Slurm executor's field, not the engine's)
  // moved from *job to *block (null when it has none), and its problems: check_slurm_block's, or
  // that this daemon's executor is not Slurm's.
  std::vector<api::FieldError> take_slurm_block(nlohmann::json* job, nlohmann::json* block) const;

  HttpResponse job_json_file(const JobRecord& r, const std::string& what);
  HttpResponse events(const HttpRequest& req, const std::string& job_id);
  HttpResponse metrics();
  HttpResponse static_file(const HttpRequest& req);
  void run_stream(StreamSink& sink, std::string job_id, bool has_last_id, long long last_id);

  const ApiConfig config_;
  JobStore& store_;
  JobQueue& queue_;
  EventBus& bus_;
  std::unique_ptr<PackingStore> packings_;  // null when uploads are off (no upload_dir)
  std::atomic<unsigned long long> requests_total_{0};
  std::atomic<int> open_streams_{0};
  const double started_at_;
};

}  // namespace server
