#include "server/daemon.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <httplib.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "api/job_runner.h"
#include "server/http_front.h"

namespace server {

namespace fs = std::filesystem;

std::string daemon_usage() {
  return "usage: demd [--listen HOST:PORT] [--data DIR] [--workers N] [--threads-per-job M]\n"
         "            [--web DIR] [--token-file FILE] [--max-body BYTES] [--max-queue N]\n"
         "            [--max-particles N] [--job-timeout-s S] [--packing-dir DIR]\n"
         "            [--max-packing-bytes BYTES] [--max-streams N] [--allow-host NAME]\n"
         "            [--min-free-bytes BYTES] [--keep-days D] [--keep-jobs N]\n"
         "            [--settled-cache-bytes BYTES] [--max-study-members N]\n"
         "            [--executor local|slurm] [--slurm-partition P] [--slurm-account A]\n"
         "            [--slurm-time S] [--slurm-cpus N] [--slurm-max-jobs N]\n"
         "            [--slurm-bin-dir DIR] [--dem-bin FILE]\n"
         "  --listen HOST:PORT   address to serve (default 127.0.0.1:8080; a non-loopback\n"
         "                       address needs --token-file)\n"
         "  --data DIR           job database and job outputs (default ./data)\n"
         "  --workers N          jobs run at once (default: from the core count)\n"
         "  --threads-per-job M  engine threads per job (default: cores / workers)\n"
         "  --web DIR            static web files served at / (default " DEMD_WEB_DIR ")\n"
         "  --token-file FILE    require \"Authorization: Bearer TOKEN\" on every /api call\n"
         "  --max-body BYTES     largest accepted request body (default 1048576)\n"
         "  --max-queue N        most waiting jobs before submissions get 503 (default 1000)\n"
         "  --max-study-members N  most member jobs of one study (422 above; default 1000)\n"
         "  --max-particles N    largest job accepted (default 2000000)\n"
         "  --job-timeout-s S    stop and fail a job running longer than S (default 0: none)\n"
         "  --packing-dir DIR    a job's params.packing may name a file inside DIR by its\n"
         "                       relative path (default: none; jobs use uploaded packings,\n"
         "                       POST /api/v1/packings, or an earlier job's, \"job:ID\")\n"
         "  --max-packing-bytes BYTES  largest packing CSV uploaded or read (default 67108864)\n"
         "  --max-streams N      event streams open at once; more get 503 (default 32)\n"
         "  --min-free-bytes BYTES  below this free space on the data folder's disk, new\n"
         "                       jobs get 507 and none starts (default 67108864)\n"
         "  --keep-days D        remove ended jobs (record and files) D days after they end\n"
         "                       (default 0: keep them)\n"
         "  --keep-jobs N        keep only the newest N ended jobs (default 0: all)\n"
         "  --settled-cache-bytes BYTES  size of the settled-packing cache, DATA/settled:\n"
         "                       a job starts from the settled packing of an earlier job of\n"
         "                       the same generation and settling (default 4294967296;\n"
         "                       0: no cache, every job settles)\n"
         "  --allow-host NAME    a host name the daemon answers to besides the loopback\n"
         "                       names (repeatable; against DNS rebinding, a loopback daemon\n"
         "                       answers only to localhost, 127.x.x.x and ::1)\n"
         "  --executor local|slurm  run jobs on this machine's worker threads (default) or\n"
         "                       hand each to Slurm as a batch job (docs/cluster.md; the data\n"
         "                       folder must be shared with the compute nodes)\n"
         "  --slurm-partition P  sbatch --partition (default: the cluster's default)\n"
         "  --slurm-account A    sbatch --account (default: the user's default)\n"
         "  --slurm-time S       time limit of each Slurm job in seconds (default 0: the\n"
         "                       partition's)\n"
         "  --slurm-cpus N       cpus per Slurm job, the run's threads (default 1)\n"
         "  --slurm-max-jobs N   Slurm jobs submitted at once; the others wait in demd's\n"
         "                       queue (default 8)\n"
         "  --slurm-bin-dir DIR  folder of sbatch, squeue and scancel (default: PATH)\n"
         "  --dem-bin FILE       the dem binary the Slurm jobs run, as the nodes see it\n"
         "                       (default: the dem beside this demd)\n";
}

bool is_loopback(const std::string& host) {
  if (host == "localhost" || host == "::1" || host == "[::1]") return true;
  // a dotted IPv4 address in 127.0.0.0/8, parsed whole ("127.0.0.1.example.com" is a name)
  in_addr a{};
  return inet_pton(AF_INET, host.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

namespace {
bool to_ll(const std::string& s, long long* v) {
  try {
    size_t pos = 0;
    *v = std::stoll(s, &pos);
    return pos == s.size();
  } catch (...) {
    return false;
  }
}
bool to_double(const std::string& s, double* v) {
  try {
    size_t pos = 0;
    *v = std::stod(s, &pos);
    return pos == s.size();
  } catch (...) {
    return false;
  }
}
}  // namespace

std::string parse_daemon_args(int argc, char** argv, DaemonOptions* o) {
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    std::string val;
    bool has_val = false;
    if (a == "-h" || a == "--help") return "help";
    if (auto eq = a.find('='); a.rfind("--", 0) == 0 && eq != std::string::npos) {
      val = a.substr(eq + 1);
      a = a.substr(0, eq);
      has_val = true;
    }
    auto next = [&](std::string* out) -> bool {
      if (has_val) {
        *out = val;
        return true;
      }
      if (i + 1 >= argc) return false;
      *out = argv[++i];
      return true;
    };
    std::string v;
    long long n = 0;
    double d = 0;
    if (a == "--listen") {
      if (!next(&v)) return "--listen needs HOST:PORT";
      auto colon = v.rfind(':');
      if (colon == std::string::npos) return "--listen needs HOST:PORT, got " + v;
      std::string host = v.substr(0, colon);
      if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
        host = host.substr(1, host.size() - 2);
      }
      if (!to_ll(v.substr(colon + 1), &n) || n < 0 || n > 65535) return "bad port in --listen " + v;
      o->host = host.empty() ? "127.0.0.1" : host;
      o->port = static_cast<int>(n);
    } else if (a == "--data") {
      if (!next(&v)) return "--data needs a folder";
      o->data_dir = v;
    } else if (a == "--web") {
      if (!next(&v)) return "--web needs a folder";
      o->web_dir = v;
    } else if (a == "--allow-host") {
      if (!next(&v) || v.empty()) return "--allow-host needs a host name";
      std::transform(v.begin(), v.end(), v.begin(), [](unsigned char c) { return std::tolower(c); });
      o->allowed_hosts.push_back(v);
    } else if (a == "--packing-dir") {
      if (!next(&v) || v.empty()) return "--packing-dir needs a folder";
      o->packing_dir = v;
    } else if (a == "--token-file") {
      if (!next(&v)) return "--token-file needs a file";
      o->token_file = v;
    } else if (a == "--workers" || a == "--threads-per-job" || a == "--max-body" ||
               a == "--max-queue" || a == "--max-particles" || a == "--max-packing-bytes" ||
               a == "--max-streams" || a == "--min-free-bytes" || a == "--max-study-members") {
      if (!next(&v) || !to_ll(v, &n) || n < 1) return a + " needs a positive integer";
      if (a == "--workers") o->workers = static_cast<int>(n);
      if (a == "--threads-per-job") o->threads_per_job = static_cast<int>(n);
      if (a == "--max-body") o->max_body = static_cast<size_t>(n);
      if (a == "--max-queue") o->max_queue = static_cast<size_t>(n);
      if (a == "--max-study-members") o->max_study_members = static_cast<size_t>(n);
      if (a == "--max-particles") o->max_particles = n;
      if (a == "--max-packing-bytes") o->max_packing_bytes = static_cast<size_t>(n);
      if (a == "--max-streams") o->max_streams = static_cast<int>(n);
      if (a == "--min-free-bytes") o->min_free_bytes = static_cast<std::uint64_t>(n);
    } else if (a == "--executor") {
      if (!next(&v) || (v != "local" && v != "slurm")) return "--executor needs local or slurm";
      o->executor = v;
    } else if (a == "--slurm-partition" || a == "--slurm-account") {
      if (!next(&v) || !is_slurm_name(v))
        return a + " needs a name of up to 64 letters, digits, '_', '.' or '-' (not first)";
      (a == "--slurm-partition" ? o->slurm.partition : o->slurm.account) = v;
    } else if (a == "--slurm-time") {
      if (!next(&v) || !to_ll(v, &n) || n < 0 || n > 31'536'000)
        return "--slurm-time needs seconds from 0 (the partition's limit) to 31536000";
      o->slurm.time_limit_s = n;
    } else if (a == "--slurm-cpus" || a == "--slurm-max-jobs") {
      if (!next(&v) || !to_ll(v, &n) || n < 1 || n > 100000) return a + " needs a positive integer";
      (a == "--slurm-cpus" ? o->slurm.cpus : o->slurm.max_jobs) = static_cast<int>(n);
    } else if (a == "--slurm-bin-dir") {
      if (!next(&v) || v.empty()) return "--slurm-bin-dir needs a folder";
      o->slurm.bin_dir = v;
    } else if (a == "--dem-bin") {
      if (!next(&v) || v.empty()) return "--dem-bin needs a file";
      o->slurm.dem_bin = v;
    } else if (a == "--keep-days") {
      if (!next(&v) || !to_double(v, &d) || d < 0) return "--keep-days needs days >= 0";
      o->keep_days = d;
    } else if (a == "--settled-cache-bytes") {
      if (!next(&v) || !to_ll(v, &n) || n < 0) return "--settled-cache-bytes needs bytes >= 0";
      o->settled_cache_bytes = static_cast<std::uint64_t>(n);
    } else if (a == "--keep-jobs") {
      if (!next(&v) || !to_ll(v, &n) || n < 0) return "--keep-jobs needs an integer >= 0";
      o->keep_jobs = n;
    } else if (a == "--job-timeout-s") {
      if (!next(&v) || !to_double(v, &d) || d < 0) return "--job-timeout-s needs seconds >= 0";
      o->job_timeout_s = d;
    } else {
      return "unknown argument " + std::string(argv[i]);
    }
  }
  return "";
}

Daemon::Daemon(DaemonOptions options, RunFn run) : opt_(std::move(options)), run_(std::move(run)) {
  if (!run_) run_ = [](const nlohmann::json& j, const api::RunOptions& o, const api::RunCallbacks& c) {
    return api::run_job(j, o, c);
  };
}

// The data folder takes writes when its file system has at least --min-free-bytes free and the
// job database writes (the records it refused are written first). Logged when it changes.
void Daemon::check_storage() {
  Storage st;
  st.min_free_bytes = opt_.min_free_bytes;
  st.free_bytes = free_bytes(opt_.data_dir);
  const bool space = st.free_bytes >= opt_.min_free_bytes;
  const bool written = space && store_->flush();
  st.read_only = store_->read_only();
  st.unsaved = store_->unsaved();
  st.disk_full = !space || store_->disk_full();
  st.ok = space && written;
  if (!space) {
    st.why = disk_full_message(st.free_bytes, opt_.min_free_bytes);
  } else if (!written) {
    st.why = store_->fault();
  }
  const auto now = std::chrono::steady_clock::now();
  if (sized_at_ == std::chrono::steady_clock::time_point{} ||
      now - sized_at_ >= std::chrono::milliseconds(opt_.data_size_interval_ms)) {
    std::uint64_t sum = 0;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(opt_.data_dir, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      std::error_code e2;
      if (it->is_regular_file(e2)) sum += it->file_size(e2);
    }
    data_bytes_ = sum;
    sized_at_ = now;
  }
  st.data_bytes = data_bytes_;
  const Storage before = storage_.get();
  if (before.ok != st.ok)
    std::fprintf(stderr, "demd: storage %s%s%s\n", st.ok ? "writable again" : "refuses writes",
                 st.ok ? "" : ": ", st.why.c_str());
  storage_.set(std::move(st));
}

Daemon::~Daemon() {
  stop();
  if (lock_fd_ >= 0) close(lock_fd_);  // a start that failed after taking the lock
}

std::string Daemon::base_url() const {
  std::string host = opt_.host.find(':') != std::string::npos ? "[" + opt_.host + "]" : opt_.host;
  return "http://" + host + ":" + std::to_string(port_);
}

namespace {

const char* status_title(int s) {
  switch (s) {
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 413: return "Payload Too Large";
    case 414: return "URI Too Long";
    case 416: return "Range Not Satisfiable";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    default: return s >= 500 ? "Server Error" : "Client Error";
  }
}

HttpRequest to_request(const httplib::Request& req) {
  HttpRequest r;
  r.method = req.method;
  r.path = req.path;
  for (const auto& [k, v] : req.params) r.query.emplace(k, v);
  for (const auto& [k, v] : req.headers) r.headers.emplace(k, v);
  r.body = req.body;
  r.remote = req.remote_addr + ":" + std::to_string(req.remote_port);
  return r;
}

void apply(HttpResponse out, httplib::Response& res) {
  res.status = out.status;
  for (const auto& [k, v] : out.headers) res.set_header(k, v);
  if (out.stream) {
    auto stream = std::move(out.stream);
    res.set_chunked_content_provider(
        out.content_type, [stream](size_t /*offset*/, httplib::DataSink& sink) {
          bool failed = false;
          StreamSink s;
          s.write = [&](const std::string& text) {
            if (failed) return false;
            if (!sink.write(text.data(), text.size())) failed = true;
            return !failed;
          };
          s.alive = [&] { return !failed && sink.is_writable(); };
          stream(s);
          if (failed) return false;
          sink.done();
          return true;
        });
    return;
  }
  if (!out.file_path.empty()) {
    std::error_code ec;
    auto size = fs::file_size(out.file_path, ec);
    auto file = std::make_shared<std::ifstream>(out.file_path, std::ios::binary);
    if (ec || !*file) {
      HttpResponse p = problem(404, "", "Not Found", "the file went away");
      res.status = 404;
      res.set_content(p.body, p.content_type);
      return;
    }
    res.set_content_provider(
        static_cast<size_t>(size), out.content_type,
        [file](size_t offset, size_t length, httplib::DataSink& sink) {
          char buf[65536];
          size_t n = std::min(length, sizeof buf);
          file->clear();
          file->seekg(static_cast<std::streamoff>(offset));
          file->read(buf, static_cast<std::streamsize>(n));
          std::streamsize got = file->gcount();
          if (got <= 0) return false;
          return sink.write(buf, static_cast<size_t>(got));
        });
    return;
  }
  res.set_content(out.body, out.content_type);
}

}  // namespace

bool Daemon::start(std::string* error) {
  if (started_) return true;
  // Writes to a client that went away must fail with EPIPE, not kill the daemon.
  std::signal(SIGPIPE, SIG_IGN);
  int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (opt_.workers <= 0) opt_.workers = std::max(1, cores / 4);
  if (opt_.threads_per_job <= 0) opt_.threads_per_job = std::max(1, cores / opt_.workers);

  std::string token = opt_.token;
  if (!opt_.token_file.empty()) {
    std::ifstream f(opt_.token_file);
    if (!f) {
      *error = "cannot read the token file " + opt_.token_file;
      return false;
    }
    std::stringstream ss;
    ss << f.rdbuf();
    token = ss.str();
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.front()))) token.erase(0, 1);
    if (token.empty()) {
      *error = "the token file " + opt_.token_file + " is empty";
      return false;
    }
  }
  if (!is_loopback(opt_.host) && token.empty()) {
    *error = "refusing to listen on the non-loopback address " + opt_.host +
             " without --token-file (anyone on the network could submit jobs)";
    return false;
  }
  try {
    fs::create_directories(fs::path(opt_.data_dir) / "jobs");
    // one daemon per data folder: a second would run the same jobs and fight over the database
    const std::string lock_path = (fs::path(opt_.data_dir) / "demd.lock").string();
    lock_fd_ = open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (lock_fd_ < 0) {
      *error = "cannot open " + lock_path + ": " + std::strerror(errno);
      return false;
    }
    if (flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
      char pid[32] = {0};
      ssize_t n = pread(lock_fd_, pid, sizeof pid - 1, 0);
      std::string who = n > 0 ? std::string(pid, static_cast<size_t>(n)) : std::string("?");
      while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
      *error = "another demd (pid " + who + ") serves the data folder " + opt_.data_dir +
               "; stop it first, or give this one its own --data";
      close(lock_fd_);
      lock_fd_ = -1;
      return false;
    }
    const std::string me = std::to_string(getpid()) + "\n";
    if (ftruncate(lock_fd_, 0) != 0 || pwrite(lock_fd_, me.data(), me.size(), 0) < 0) {
      // the lock holds without the pid; only the message to a second daemon is poorer
    }
    store_ = std::make_unique<JobStore>((fs::path(opt_.data_dir) / "demd.sqlite").string());
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  long long first_event =
      std::chrono::duration_cast<std::chrono::milliseconds>(
          std::chrono::system_clock::now().time_since_epoch()).count() * 1000;
  bus_ = std::make_unique<EventBus>(10000, first_event);
  api::PackingAccess packing = api::PackingAccess::none();
  packing.upload_dir = (fs::path(opt_.data_dir) / "packings").string();
  packing.jobs_dir = (fs::path(opt_.data_dir) / "jobs").string();
  packing.max_bytes = opt_.max_packing_bytes;
  if (!opt_.packing_dir.empty()) {
    std::error_code ec;
    if (!fs::is_directory(opt_.packing_dir, ec)) {
      *error = "--packing-dir " + opt_.packing_dir + " is not a folder";
      return false;
    }
    packing.import_dir = fs::absolute(opt_.packing_dir, ec).string();
  }
  check_storage();  // before the queue starts: no job starts on a full disk
  if (opt_.executor == "slurm") {
    SlurmConfig sc = opt_.slurm;
    sc.packing = packing;
    if (opt_.settled_cache_bytes > 0) sc.prepared_dir = (fs::path(opt_.data_dir) / "settled").string();
    if (sc.dem_bin.empty()) {
      std::error_code ec;
      sc.dem_bin = (fs::read_symlink("/proc/self/exe", ec).parent_path() / "dem").string();
    }
    slurm_ = std::make_unique<SlurmExecutor>(sc, *store_);
    if (std::string why = slurm_->check(); !why.empty()) {
      *error = "--executor slurm: " + why;
      return false;
    }
    // the Slurm jobs are the workers, each running on its own cpus
    opt_.workers = sc.max_jobs;
    opt_.threads_per_job = sc.cpus;
    run_ = slurm_->run_fn();
  }
  QueueConfig qc;
  if (slurm_) qc.goes_first = &SlurmExecutor::holds_slurm_job;
  qc.packing = packing;
  qc.storage = &storage_;
  qc.data_dir = opt_.data_dir;
  if (opt_.settled_cache_bytes > 0) {
    qc.prepared_dir = (fs::path(opt_.data_dir) / "settled").string();
    qc.prepared_max_bytes = opt_.settled_cache_bytes;
  }
  qc.workers = opt_.workers;
  qc.threads_per_job = opt_.threads_per_job;
  qc.max_queue = opt_.max_queue;
  qc.job_timeout_s = opt_.job_timeout_s;
  qc.checkpoint_interval_s = opt_.checkpoint_interval_s;
  qc.on_state = [this](const JobRecord& r) { publish_study_event(*store_, *bus_, r); };
  queue_ = std::make_unique<JobQueue>(qc, *store_, *bus_, run_);
  ApiConfig ac;
  ac.web_dir = opt_.web_dir;
  ac.token = token;
  ac.max_body = opt_.max_body;
  ac.max_study_members = opt_.max_study_members;
  ac.limits.max_particles = opt_.max_particles;
  ac.packing = packing;
  ac.storage = &storage_;
  ac.slurm_options = slurm_ != nullptr;
  ac.max_streams = opt_.max_streams;
  if (is_loopback(opt_.host)) {
    // against DNS rebinding: a page of another site resolved to 127.0.0.1 sends its own name
    ac.allowed_hosts = {"localhost", "127.0.0.1", "::1"};
    if (std::find(ac.allowed_hosts.begin(), ac.allowed_hosts.end(), opt_.host) == ac.allowed_hosts.end())
      ac.allowed_hosts.push_back(opt_.host);
  }
  if (!ac.allowed_hosts.empty() || !opt_.allowed_hosts.empty()) {
    for (const auto& h : opt_.allowed_hosts) ac.allowed_hosts.push_back(h);
  }
  ac.sse_keepalive = std::chrono::milliseconds(opt_.sse_keepalive_ms);
  api_ = std::make_unique<Api>(ac, *store_, *queue_, *bus_);

  int nthreads = std::max(4, opt_.http_threads);
  FrontLimits fl;
  fl.threads = nthreads;
  // packing uploads may be larger than a job; each route checks its own limit
  fl.max_body = std::max(opt_.max_body, opt_.max_packing_bytes);
  fl.header_deadline = std::chrono::milliseconds(opt_.header_deadline_ms);
  http_ = std::make_unique<GuardedServer>(fl);
  http_->new_task_queue = [nthreads] { return new httplib::ThreadPool(nthreads); };
  http_->set_payload_max_length(fl.max_body);
  http_->set_read_timeout(10, 0);
  http_->set_write_timeout(5, 0);
  Api* api = api_.get();
  httplib::Server::Handler handler = [api](const httplib::Request& req, httplib::Response& res) {
    apply(api->handle(to_request(req)), res);
  };
  http_->Get(".*", handler);
  http_->Post(".*", handler);
  http_->Put(".*", handler);
  http_->Patch(".*", handler);
  http_->Delete(".*", handler);
  http_->Options(".*", handler);
  size_t max_body = std::max(opt_.max_body, opt_.max_packing_bytes);
  // Errors httplib produces itself (body over the limit, unparsable request) get a problem body.
  httplib::Server::HandlerWithResponse on_error = [max_body](const httplib::Request&,
                                                             httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    HttpResponse p =
        res.status == 413
            ? problem(413, "body-too-large", "Payload Too Large",
                      "this daemon accepts request bodies of at most " + std::to_string(max_body) +
                          " bytes (demd --max-body for jobs, --max-packing-bytes for packings)")
            : problem(res.status, "", status_title(res.status),
                      res.status == 400   ? "the request line or a header could not be parsed"
                      : res.status == 414 ? "the request line is longer than 8192 bytes"
                                          : "");
    res.set_content(p.body, p.content_type);
    return httplib::Server::HandlerResponse::Handled;
  };
  http_->set_error_handler(on_error);
  http_->set_logger([](const httplib::Request& req, const httplib::Response& res) {
    std::fprintf(stderr, "demd: %s:%d %s %s -> %d\n", req.remote_addr.c_str(), req.remote_port,
                 req.method.c_str(), req.path.c_str(), res.status);
  });

  if (opt_.port == 0) {
    int p = http_->bind_to_any_port(opt_.host);
    if (p <= 0) {
      *error = "cannot listen on " + opt_.host;
      return false;
    }
    port_ = p;
  } else {
    if (!http_->bind_to_port(opt_.host, opt_.port)) {
      *error = "cannot listen on " + opt_.host + ":" + std::to_string(opt_.port) +
               " (in use, or not an address of this machine)";
      return false;
    }
    port_ = opt_.port;
  }
  queue_->start();
  monitor_ = std::thread([this] {
    while (!monitor_stop_) {
      for (int t = 0; t < opt_.storage_check_ms && !monitor_stop_; t += 50)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (monitor_stop_) break;
      check_storage();
      const auto now = std::chrono::steady_clock::now();
      if ((opt_.keep_days > 0 || opt_.keep_jobs > 0) &&
          now - pruned_at_ >= std::chrono::milliseconds(opt_.prune_interval_ms)) {
        queue_->prune(opt_.keep_days, static_cast<size_t>(opt_.keep_jobs));
        pruned_at_ = now;
      }
    }
  });
  listen_thread_ = std::thread([this] { http_->listen_after_bind(); });
  // httplib's stop() does nothing before the accept loop runs: a stop right after the start
  // would leave that loop running and the join in stop() waiting forever
  for (int i = 0; i < 5000 && !http_->is_running(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  started_ = true;
  std::fprintf(stderr, "demd: listening on %s (data %s, %d %s x %d threads%s)\n",
               base_url().c_str(), opt_.data_dir.c_str(), opt_.workers,
               slurm_ ? "Slurm jobs" : "workers", opt_.threads_per_job,
               token.empty() ? "" : ", bearer token required");
  return true;
}

void Daemon::stop() {
  if (!started_ || stopped_) return;
  stopped_ = true;
  bus_->close();     // event streams end
  http_->stop();     // no new connections; in-flight requests finish
  if (listen_thread_.joinable()) listen_thread_.join();
  // Slurm jobs keep running (the next start re-attaches to them); local ones checkpoint
  if (slurm_) slurm_->detach();
  queue_->shutdown();  // running jobs go back to "queued"
  monitor_stop_ = true;
  if (monitor_.joinable()) monitor_.join();
  store_->flush();  // what the disk refused while the daemon ran, if it takes it now
  if (lock_fd_ >= 0) {
    close(lock_fd_);  // releases the data folder's lock
    lock_fd_ = -1;
  }
  std::fprintf(stderr, "demd: stopped\n");
}

}  // namespace server
