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

struct ApiConfig {
  std::string web_dir;              // static files served at / (empty: none)
  std::string token;                // when non-empty every /api call needs "Bearer TOKEN"
  size_t max_body = 1 << 20;        // bytes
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
};

class Api {
 public:
  Api(ApiConfig config, JobStore& store, JobQueue& queue, EventBus& bus);

  HttpResponse handle(const HttpRequest& req);

  unsigned long long requests_total() const { return requests_total_; }
  int open_streams() const { return open_streams_; }

 private:
  HttpResponse route_api(const HttpRequest& req, const std::vector<std::string>& seg);
  bool cross_site_ok(const HttpRequest& req, HttpResponse* refusal) const;
  bool storage_ok(HttpResponse* refusal) const;
  HttpResponse submit(const HttpRequest& req);
  HttpResponse packings(const HttpRequest& req, const std::vector<std::string>& seg);
  HttpResponse list_jobs(const HttpRequest& req);
  HttpResponse job_files(const HttpRequest& req, const JobRecord& r, const std::string& what,
                         const std::vector<std::string>& seg);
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
