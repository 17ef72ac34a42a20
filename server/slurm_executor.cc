#include "server/slurm_executor.h"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <regex>
#include <sstream>

#include "api/file_io.h"

extern char** environ;

namespace server {

using nlohmann::json;
namespace fs = std::filesystem;

bool is_slurm_name(const std::string& s) {
  static const std::regex name("[A-Za-z0-9_.][A-Za-z0-9_.-]{0,63}");
  return std::regex_match(s, name);
}

std::vector<api::FieldError> check_slurm_block(const json& block) {
  std::vector<api::FieldError> errs;
  if (!block.is_object()) return {{"/slurm", "must be an object of per-job Slurm options"}};
  for (const auto& [k, v] : block.items()) {
    const std::string p = "/slurm/" + k;
    if (k == "partition") {
      if (!v.is_string() || !is_slurm_name(v.get<std::string>()))
        errs.push_back({p, "must be a partition name: 1 to 64 letters, digits, '_', '.' or '-', "
                           "not starting with '-'"});
    } else if (k == "time_limit_s") {
      if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 31'536'000)
        errs.push_back({p, "must be an integer number of seconds from 1 to 31536000 (365 days)"});
    } else if (k == "cpus") {
      if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 1024)
        errs.push_back({p, "must be an integer from 1 to 1024 (cpus per task, the run's threads)"});
    } else {
      errs.push_back({p, "unknown field (the Slurm options of a job: partition, time_limit_s, cpus)"});
    }
  }
  return errs;
}

CommandResult run_command(const std::vector<std::string>& argv) {
  CommandResult r;
  int out[2], err[2];
  if (pipe2(out, O_CLOEXEC) != 0) {
    r.error = std::strerror(errno);
    return r;
  }
  if (pipe2(err, O_CLOEXEC) != 0) {
    r.error = std::strerror(errno);
    close(out[0]);
    close(out[1]);
    return r;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err[1], 2);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(out[1]);
  close(err[1]);
  if (rc != 0) {
    r.error = "cannot run " + argv[0] + ": " + std::strerror(rc);
    close(out[0]);
    close(err[0]);
    return r;
  }
  pollfd fds[2] = {{out[0], POLLIN, 0}, {err[0], POLLIN, 0}};
  std::string* dst[2] = {&r.out, &r.err};
  int open_fds = 2;
  char buf[4096];
  while (open_fds > 0) {
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = read(fds[k].fd, buf, sizeof buf);
      if (n > 0) {
        dst[k]->append(buf, static_cast<size_t>(n));
      } else if (n == 0 || errno != EINTR) {
        close(fds[k].fd);
        fds[k].fd = -1;
        --open_fds;
      }
    }
  }
  for (auto& f : fds)
    if (f.fd >= 0) close(f.fd);
  int ws = 0;
  while (waitpid(pid, &ws, 0) < 0 && errno == EINTR) {
  }
  r.status = WIFEXITED(ws) ? WEXITSTATUS(ws) : 128 + (WIFSIGNALED(ws) ? WTERMSIG(ws) : 0);
  return r;
}

namespace {

void log(const char* fmt, const std::string& a, const std::string& b = "") {
  std::fprintf(stderr, fmt, a.c_str(), b.c_str());
}

std::string trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  return s.substr(i);
}

// A word for the batch script's shell: single-quoted, its quotes escaped.
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Slurm keeps a time limit in whole minutes: seconds rounded up to the next minute.
long long whole_minutes_s(long long s) { return (s + 59) / 60 * 60; }

// Slurm's time format, days-hours:minutes:seconds.
std::string slurm_time(long long s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%lld-%02lld:%02lld:%02lld", s / 86400, s / 3600 % 24,
                s / 60 % 60, s % 60);
  return buf;
}

// A Slurm job state after which the job does not run again (the batch job is not requeued:
// the script says --no-requeue).
bool is_final_state(const std::string& s) {
  static const char* finals[] = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL",
                                 "OUT_OF_MEMORY", "PREEMPTED", "BOOT_FAIL", "DEADLINE"};
  for (const char* f : finals)
    if (s == f) return true;
  return false;
}

// The last lines of the Slurm output file (at most 8 lines, 1500 characters), on one line.
std::string output_tail(const std::string& path) {
  std::string text;
  if (!api::read_file(path, &text)) return "";
  if (text.size() > 1500) text = text.substr(text.size() - 1500);
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    line = trim(line);
    if (!line.empty()) lines.push_back(line);
  }
  if (lines.size() > 8) lines.erase(lines.begin(), lines.end() - 8);
  std::string out;
  for (const auto& l : lines) out += (out.empty() ? "" : " | ") + l;
  return out;
}

json read_json(const std::string& path) {
  std::string text;
  if (!api::read_file(path, &text)) return nullptr;
  json j = json::parse(text, nullptr, false);
  return j.is_discarded() ? json(nullptr) : j;
}

}  // namespace

SlurmExecutor::SlurmExecutor(SlurmConfig config, JobStore& store)
    : config_(std::move(config)), store_(store) {
  poller_ = std::thread([this] { poll_loop(); });
}

SlurmExecutor::~SlurmExecutor() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (poller_.joinable()) poller_.join();
}

std::string SlurmExecutor::bin(const std::string& name) const {
  return config_.bin_dir.empty() ? name : (fs::path(config_.bin_dir) / name).string();
}

std::string SlurmExecutor::check() const {
  std::error_code ec;
  if (config_.dem_bin.empty() || !fs::path(config_.dem_bin).is_absolute() ||
      !fs::is_regular_file(config_.dem_bin, ec) || access(config_.dem_bin.c_str(), X_OK) != 0)
    return "the dem binary the Slurm jobs run (" + config_.dem_bin +
           ") is not an executable file given by an absolute path (--dem-bin)";
  for (const char* cmd : {"sbatch", "scancel", "squeue"}) {
    CommandResult r = run_command({bin(cmd), "--version"});
    if (r.status < 0)
      return r.error + "; install Slurm's client commands or give their folder with --slurm-bin-dir";
    if (r.status != 0)
      return bin(cmd) + " --version failed (" + trim(r.err) +
             "): the cluster's configuration is not found (SLURM_CONF, /etc/slurm/slurm.conf)";
  }
  CommandResult r = run_command({bin("squeue"), "-h", "-o", "%i", "-u", std::to_string(getuid())});
  if (r.status != 0)
    return "the Slurm controller does not answer squeue: " + trim(r.err + r.error);
  return "";
}

RunFn SlurmExecutor::run_fn() {
  return [this](const json& job, const api::RunOptions& o, const api::RunCallbacks& c) {
    return run(job, o, c);
  };
}

void SlurmExecutor::detach() { detached_ = true; }

bool SlurmExecutor::holds_slurm_job(const JobRecord& r) {
  return !is_terminal(r.state) && r.executor.is_object() && r.executor.value("kind", "") == "slurm" &&
         r.executor.value("slurm_job_id", 0LL) > 0;
}

long long SlurmExecutor::find_by_name(const std::string& id) const {
  CommandResult r = run_command({bin("squeue"), "-h", "-t", "PENDING,RUNNING,SUSPENDED", "-o",
                                 "%i", "-u", std::to_string(getuid()), "-n", "demd-" + id});
  if (r.status != 0) return 0;
  std::istringstream in(r.out);
  long long sid = 0;
  in >> sid;
  return sid > 0 ? sid : 0;
}

void SlurmExecutor::poll_loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    if (!tracked_.empty()) {
      lock.unlock();
      poll_once();
      lock.lock();
    }
    cv_.wait_for(lock, std::chrono::duration<double>(config_.poll_s));
  }
}

void SlurmExecutor::poll_once() {
  std::string ids;
  std::vector<long long> asked;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [sid, t] : tracked_) {
      ids += (ids.empty() ? "" : ",") + std::to_string(sid);
      asked.push_back(sid);
    }
  }
  if (ids.empty()) return;
  // one call for all: finished jobs too (-t all), as long as the controller keeps them
  // (MinJobAge); no accounting daemon (sacct) is needed
  CommandResult r = run_command({bin("squeue"), "-h", "-t", "all", "-j", ids, "-O",
                                 "JobID:|,State:|,Reason:|,exit_code:|"});
  std::map<long long, Tracked> seen;
  bool all_unknown = false;
  if (r.status != 0) {
    // squeue fails with this when none of the ids is known any more; any other failure (the
    // controller does not answer) says nothing about the jobs: they are asked again
    if (r.err.find("Invalid job id") == std::string::npos) {
      static std::atomic<int> said{0};
      if (said++ % 60 == 0) log("demd: squeue failed: %s%s\n", trim(r.err + r.error));
      return;
    }
    all_unknown = true;
  } else {
    std::istringstream in(r.out);
    for (std::string line; std::getline(in, line);) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string part; std::getline(ls, part, '|');) f.push_back(trim(part));
      if (f.size() < 4) continue;
      try {
        Tracked t;
        t.state = f[1];
        t.reason = f[2];
        t.exit_raw = f[3].empty() ? 0 : std::stoi(f[3]);
        seen[std::stoll(f[0])] = t;
      } catch (...) {
      }
    }
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (long long sid : asked) {
      auto at = tracked_.find(sid);
      if (at == tracked_.end()) continue;  // no longer followed
      Tracked& t = at->second;
      ++t.answers;
      auto it = seen.find(sid);
      if (!all_unknown && it != seen.end()) {
        t.state = it->second.state;
        t.reason = it->second.reason;
        t.exit_raw = it->second.exit_raw;
        t.unknown = false;
      } else {
        t.unknown = true;
      }
    }
  }
  cv_.notify_all();
}

api::RunResult SlurmExecutor::run(const json& job, const api::RunOptions& opts,
                                  const api::RunCallbacks& cb) {
  using S = api::RunResult::Status;
  api::RunResult res;
  std::error_code ec;
  const std::string dir = fs::absolute(opts.out_dir, ec).string();
  const std::string id = fs::path(opts.out_dir).filename().string();
  const std::optional<JobRecord> rec = store_.get(id);
  if (!rec) {
    res.error = "internal error: the Slurm executor has no record of job " + id;
    return res;
  }
  const json block = job.is_object() && job.contains("slurm") ? job["slurm"] : json::object();
  // the cpus asked of Slurm: the job's slurm.cpus, else its numerics.threads when it sets them,
  // else the daemon's --slurm-cpus; the run uses as many threads (any count gives the same
  // result to the bit)
  const int threads = job.is_object() && job.contains("numerics") && job["numerics"].is_object()
                          ? job["numerics"].value("threads", 0)
                          : 0;
  const int cpus = block.value("cpus", threads > 0 ? threads : config_.cpus);
  const std::string partition = block.value("partition", config_.partition);
  const long long time_limit_s = whole_minutes_s(block.value("time_limit_s", config_.time_limit_s));
  const std::string summary_path = dir + "/summary.json";

  // Re-attach to the Slurm job of this attempt, when the record holds one (or, after a crash
  // between sbatch and the record, when Slurm holds one named after the job).
  long long sid = holds_slurm_job(*rec) ? rec->executor.value("slurm_job_id", 0LL) : 0;
  if (sid == 0 && rec->resume) sid = find_by_name(id);
  auto follow = [&](long long s) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      tracked_[s].users += 1;
    }
    cv_.notify_all();  // the poller asks at once
  };
  auto unfollow = [&](long long s) {
    std::lock_guard<std::mutex> lock(mu_);
    if (--tracked_[s].users <= 0) tracked_.erase(s);
  };
  if (sid > 0) {
    follow(sid);
    Tracked t;
    {
      // squeue's first answer about it (the controller may take a while to answer); a cancel
      // or a shutdown meanwhile goes on below
      std::unique_lock<std::mutex> lock(mu_);
      for (int k = 0; k < 120 && !stop_ && tracked_[sid].answers == 0; ++k) {
        if (opts.cancel && *opts.cancel) break;
        cv_.wait_for(lock, std::chrono::milliseconds(250));
      }
      t = tracked_[sid];
    }
    if (t.unknown) {
      unfollow(sid);
      std::fprintf(stderr, "demd: job %s: Slurm no longer knows its Slurm job %lld%s\n",
                   id.c_str(), sid, fs::exists(summary_path, ec) ? "; its summary.json is there"
                                                                 : "; submitting it again");
      if (fs::exists(summary_path, ec)) {
        res.summary = read_json(summary_path);
        if (!res.summary.is_null()) {
          res.status = S::kSucceeded;
          return res;
        }
      }
      sid = 0;
    } else {
      std::fprintf(stderr, "demd: job %s: re-attached to Slurm job %lld (%s)\n", id.c_str(), sid,
                   t.state.empty() ? "state not known yet" : t.state.c_str());
      if (!holds_slurm_job(*rec))
        store_.modify(id, [&](JobRecord& x) {
          x.executor = {{"kind", "slurm"}, {"slurm_job_id", sid}};
        });
    }
  }

  if (sid == 0) {
    // submit: the job (without its Slurm options, which are not the engine's) and the script
    json engine_job = job;
    engine_job.erase("slurm");
    if (threads > 0) engine_job["numerics"]["threads"] = cpus;
    const bool resume = opts.resume && fs::exists(dir + "/checkpoint.bin", ec);
    std::ostringstream sh;
    sh << "#!/bin/sh\n"
       << "# written by demd (server/slurm_executor.cc): runs demd job " << id
       << " in this folder\n"
       << "#SBATCH --job-name=demd-" << id << "\n"
       << "#SBATCH --output=" << dir << "/slurm-%j.out\n"
       << "#SBATCH --chdir=" << dir << "\n"
       << "#SBATCH --ntasks=1\n"
       << "#SBATCH --cpus-per-task=" << cpus << "\n"
       << "#SBATCH --no-requeue\n";
    if (!partition.empty()) sh << "#SBATCH --partition=" << partition << "\n";
    if (!config_.account.empty()) sh << "#SBATCH --account=" << config_.account << "\n";
    if (time_limit_s > 0) sh << "#SBATCH --time=" << slurm_time(time_limit_s) << "\n";
    sh << "exec " << shell_quote(config_.dem_bin) << " run " << shell_quote(dir + "/job.json")
       << " --out " << shell_quote(dir) << " --threads " << cpus << " --quiet"
       << (resume ? " --resume" : "");
    const std::pair<const char*, const std::string*> folders[] = {
        {"--packing-uploads", &config_.packing.upload_dir},
        {"--packing-jobs", &config_.packing.jobs_dir},
        {"--packing-dir", &config_.packing.import_dir}};
    for (const auto& [flag, folder] : folders)
      if (!folder->empty()) sh << " " << flag << " " << shell_quote(fs::absolute(*folder, ec).string());
    if (config_.prepared_dir.empty()) sh << " --no-cache";
    else sh << " --cache " << shell_quote(fs::absolute(config_.prepared_dir, ec).string());
    sh << "\n";
    fs::remove(dir + "/progress.json", ec);  // an earlier attempt's, not this run's
    if (!api::make_dirs(dir) || !api::write_atomic(dir + "/job.json", engine_job.dump(2)) ||
        !api::write_atomic(dir + "/slurm.sh", sh.str())) {
      res.error = "cannot write the job's files in " + dir + ": " + std::strerror(errno);
      return res;
    }
    CommandResult r = run_command({bin("sbatch"), "--parsable", dir + "/slurm.sh"});
    try {
      sid = r.status == 0 ? std::stoll(r.out) : 0;  // "ID" or "ID;CLUSTER"
    } catch (...) {
      sid = 0;
    }
    if (sid <= 0) {
      res.error = "sbatch refused the job: " + trim(r.err + r.error + (r.status == 0 ? r.out : ""));
      return res;
    }
    json ex = {{"kind", "slurm"},   {"slurm_job_id", sid}, {"cpus", cpus},
               {"submitted_at", iso8601(now_unix())}};
    if (!partition.empty()) ex["partition"] = partition;
    if (time_limit_s > 0) ex["time_limit_s"] = time_limit_s;
    store_.modify(id, [&](JobRecord& x) { x.executor = ex; });  // durable before following it
    std::fprintf(stderr, "demd: job %s: submitted as Slurm job %lld%s\n", id.c_str(), sid,
                 resume ? " (resuming from its checkpoint)" : "");
    follow(sid);
  }

  // Follow: the run's files every 0.25 s, Slurm's state from the poller.
  std::string last_progress;
  size_t frames_sent = 0;
  auto read_files = [&] {
    std::string text;
    if (cb.on_progress && api::read_file(dir + "/progress.json", &text) && text != last_progress) {
      json p = json::parse(text, nullptr, false);
      if (p.is_object()) {
        last_progress = text;
        cb.on_progress(p);
      }
    }
    json index = read_json(dir + "/frames/index.json");
    if (index.is_array()) {
      for (; frames_sent < index.size(); ++frames_sent)
        if (cb.on_frame) cb.on_frame(index[frames_sent]);
    }
  };
  bool scancelled = false;
  Tracked t;
  for (;;) {
    read_files();
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait_for(lock, std::chrono::milliseconds(250), [&] { return stop_; });
      t = tracked_[sid];
    }
    if (t.answers > 0 && (t.unknown || is_final_state(t.state))) break;
    if (opts.cancel && *opts.cancel) {
      if (detached_) {
        unfollow(sid);
        std::fprintf(stderr, "demd: job %s: left running as Slurm job %lld\n", id.c_str(), sid);
        res.status = S::kCancelled;
        return res;
      }
      if (!scancelled) {
        CommandResult r = run_command({bin("scancel"), std::to_string(sid)});
        if (r.status != 0)
          std::fprintf(stderr, "demd: job %s: scancel %lld failed: %s\n", id.c_str(), sid,
                       trim(r.err + r.error).c_str());
        scancelled = true;
      }
    }
  }
  unfollow(sid);
  read_files();

  const std::string out_file = dir + "/slurm-" + std::to_string(sid) + ".out";
  // the run's own message when it gave one (dem run prints "dem: run failed: WHY"), else the
  // end of the output file
  std::string tail = output_tail(out_file);
  const std::string said = "dem: run failed: ";
  if (const size_t at = tail.rfind(said); at != std::string::npos) {
    tail = tail.substr(at + said.size());
    tail = tail.substr(0, tail.find(" | "));
  }
  const std::string with_tail = tail.empty() ? "" : ": " + tail + " (" + out_file + ")";
  char code[64];
  std::snprintf(code, sizeof code, "exit code %d:%d", (t.exit_raw >> 8) & 0xff, t.exit_raw & 0x7f);
  const std::string slurm_job = "Slurm job " + std::to_string(sid);
  // a shared file system may show the node's last files a little later than Slurm's end (an
  // NFS client's cached look-ups): a completed job's summary is waited for a while
  for (int k = 0; k < config_.summary_wait_s * 4 && t.state == "COMPLETED" &&
                  !fs::exists(summary_path, ec); ++k) {
    fs::directory_iterator(dir, ec);  // reading the folder refreshes a cached look-up
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  if ((t.state == "COMPLETED" || t.unknown) && fs::exists(summary_path, ec)) {
    res.summary = read_json(summary_path);
    if (!res.summary.is_null()) {
      res.status = S::kSucceeded;
      return res;
    }
  }
  if (t.state == "CANCELLED" && scancelled) {
    res.status = S::kCancelled;
    return res;
  }
  if (t.unknown) {
    res.error = slurm_job + " is no longer known to Slurm (it keeps an ended job MinJobAge " +
                "seconds) and the run left no summary.json" + with_tail;
  } else if (t.state == "CANCELLED") {
    res.error = slurm_job + " was cancelled outside demd (scancel by hand, or by an " +
                "administrator)" + with_tail;
  } else if (t.state == "TIMEOUT") {
    res.error = slurm_job + " reached its time limit (TIMEOUT; " +
                (time_limit_s > 0 ? std::to_string(time_limit_s) + " s"
                                  : std::string("the partition's default")) +
                "): raise demd --slurm-time or the job's slurm.time_limit_s" + with_tail;
  } else if (t.state == "COMPLETED") {
    res.error = slurm_job + " completed without writing " + summary_path + with_tail;
  } else {
    res.error = slurm_job + " ended " + t.state + " (" + code +
                (t.reason.empty() || t.reason == "None" ? "" : ", " + t.reason) + ")" + with_tail;
  }
  return res;
}

}  // namespace server
