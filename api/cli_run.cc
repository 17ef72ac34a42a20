// cli_run.cc: `dem run`, `dem scene`, `dem validate`.
#include "api/cli_run.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>

#include "api/file_io.h"
#include "api/job_runner.h"
#include "api/job_schema.h"

namespace api {
namespace {

using nlohmann::json;

std::atomic<bool> g_cancel{false};
void on_signal(int) { g_cancel = true; }

int usage() {
  std::fprintf(stderr,
               "usage: dem run JOB.json --out DIR [--threads N] [--quiet] [--resume]\n"
               "               [--cache DIR | --no-cache]\n"
               "               [--packing-uploads DIR] [--packing-jobs DIR] [--packing-dir DIR]\n"
               "         --cache DIR: settled packings are kept in and reused from DIR (default:\n"
               "         $DEMD_CACHE_DIR, else $XDG_CACHE_HOME/demd/settled, else ~/.cache/demd/settled)\n"
               "         --packing-*: a daemon's folders; params.packing is read as it reads it\n"
               "       dem scene NAME            (earth_pressure | box_settle | triaxial | biaxial)\n"
               "       dem validate JOB.json\n");
  return 2;
}

// Reads and parses a job file; prints the problem and returns false on failure.
bool load_job(const std::string& path, json* job) {
  std::ifstream in(path);
  if (!in) {
    std::fprintf(stderr, "dem: cannot open %s\n", path.c_str());
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  *job = json::parse(ss.str(), nullptr, false);
  if (job->is_discarded()) {
    // re-parse with exceptions to get the position of the error
    try {
      const json again = json::parse(ss.str());  // throws here
      static_cast<void>(again);
    } catch (const json::parse_error& e) {
      std::fprintf(stderr, "dem: %s is not valid JSON: %s\n", path.c_str(), e.what());
    }
    return false;
  }
  const auto errs = validate_job(*job);
  if (!errs.empty()) {
    std::fprintf(stderr, "dem: %s is not a valid job:\n", path.c_str());
    for (auto& e : errs) std::fprintf(stderr, "  %s: %s\n", e.pointer.empty() ? "/" : e.pointer.c_str(), e.message.c_str());
    return false;
  }
  return true;
}

void draw_bar(const json& p) {
  const double frac = p.value("overall", p.value("progress", 0.0));
  const int width = 30;
  const int fill = static_cast<int>(frac * width + 0.5);
  std::string bar(fill, '#');
  bar.resize(width, '.');
  std::fprintf(stderr, "\r[%s] %5.1f%% %-6s", bar.c_str(), 100 * frac, p.value("phase", "").c_str());
  if (p.contains("u_over_h")) std::fprintf(stderr, " u/h %.4f K %7.2f", p["u_over_h"].get<double>(), p["K"].get<double>());
  if (p.contains("axial_strain"))  // the element tests
    std::fprintf(stderr, " eps_a %.4f s1 %8.3g s3 %8.3g Pa", p["axial_strain"].get<double>(),
                 p["sigma_1"].get<double>(), p["sigma_3"].get<double>());
  const double eta = p.value("eta_s", -1.0);
  std::fprintf(stderr, " contacts %lld", static_cast<long long>(p.value("contacts", 0LL)));
  if (eta >= 0) std::fprintf(stderr, " eta %4.0fs ", eta);
  else std::fprintf(stderr, " eta    ?  ");
  std::fflush(stderr);
}

// The settled-packing cache of `dem run` (prepared_cache.h): $DEMD_CACHE_DIR, else the XDG
// cache folder; "" where neither it nor $HOME is set.
std::string default_cache_dir() {
  if (const char* d = std::getenv("DEMD_CACHE_DIR"); d && *d) return d;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/demd/settled";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/demd/settled";
  return "";
}

// The cache keeps at most this much [bytes]; the least recently used entries go first.
constexpr std::uint64_t kCliCacheBytes = 2ull << 30;

int cmd_run(int argc, char** argv) {
  std::string job_path, out, cache = default_cache_dir();
  int threads = 0;
  bool quiet = false, resume = false;
  PackingAccess daemon_packing = PackingAccess::none();
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--resume") resume = true;
    else if (a == "--threads" && i + 1 < argc) threads = std::atoi(argv[++i]);
    else if (a == "--quiet") quiet = true;
    else if (a == "--cache" && i + 1 < argc) cache = argv[++i];
    else if (a == "--no-cache") cache.clear();
    // a daemon's packing folders, for a run it hands to another machine (the Slurm executor):
    // params.packing is then read as that daemon reads it (api/packing_source.h)
    else if (a == "--packing-uploads" && i + 1 < argc) daemon_packing.upload_dir = argv[++i];
    else if (a == "--packing-jobs" && i + 1 < argc) daemon_packing.jobs_dir = argv[++i];
    else if (a == "--packing-dir" && i + 1 < argc) daemon_packing.import_dir = argv[++i];
    else if (!a.empty() && a[0] != '-' && job_path.empty()) job_path = a;
    else return usage();
  }
  if (job_path.empty() || out.empty()) return usage();
  json job;
  if (!load_job(job_path, &job)) return 2;
  RunOptions opt;
  opt.out_dir = out;
  opt.threads = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  opt.cancel = &g_cancel;
  opt.resume = resume;  // continue from DIR/checkpoint.bin when there is one
  opt.prepared_dir = cache;
  opt.prepared_max_bytes = kCliCacheBytes;
  if (!daemon_packing.upload_dir.empty() || !daemon_packing.jobs_dir.empty() ||
      !daemon_packing.import_dir.empty())
    opt.packing = daemon_packing;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  RunCallbacks cb;
  // DIR/progress.json: the latest progress event, replaced atomically about every 0.5 s, for a
  // daemon that follows a run it does not host (the Slurm executor, server/slurm_executor.h)
  const std::string progress_path = out + "/progress.json";
  auto last_write = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  cb.on_progress = [&](const json& p) {
    if (p.contains("settled_packing")) {
      std::fprintf(stderr, "dem: the settled packing of %s is reused (cache entry %s)\n",
                   p["settled_packing"].value("from_job", "").c_str(),
                   p["settled_packing"].value("key", "").c_str());
    }
    if (!quiet) draw_bar(p);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_write < std::chrono::milliseconds(500)) return;
    last_write = now;
    write_atomic(progress_path, p.dump(), false);  // a lost update is replaced by the next
  };
  RunResult r = run_job(job, opt, cb);
  if (!quiet) std::fprintf(stderr, "\n");
  if (r.status == RunResult::Status::kSucceeded) {
    std::printf("%s\n", r.summary.dump().c_str());
    return 0;
  }
  if (r.status == RunResult::Status::kCancelled) {
    std::fprintf(stderr, "dem: cancelled; checkpoint kept in %s (continue with: dem run %s --out %s --resume)\n",
                 out.c_str(), job_path.c_str(), out.c_str());
    return 1;
  }
  std::fprintf(stderr, "dem: run failed: %s\n", r.error.c_str());
  std::printf("%s\n", json{{"error", r.error}}.dump().c_str());
  return 1;
}

}  // namespace

int cli_run(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string cmd = argv[1];
  if (cmd == "run") return cmd_run(argc, argv);
  if (cmd == "scene") {
    if (argc != 3) return usage();
    try {
      std::printf("%s\n", default_job(argv[2]).dump(2).c_str());
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "dem: %s\n", e.what());
      return 2;
    }
  }
  if (cmd == "validate") {
    if (argc != 3) return usage();
    json job;
    if (!load_job(argv[2], &job)) return 2;
    std::printf("%s\n", normalize_job(job).dump(2).c_str());
    return 0;
  }
  return usage();
}

}  // namespace api
