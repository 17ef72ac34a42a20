// Helpers for the daemon tests: a controllable fake runner and an in-process daemon on a free
// loopback port with a temporary data folder.
#pragma once
#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "server/daemon.h"
#include "tests/common/temp_dir.h"

namespace testing_server {

namespace fs = std::filesystem;
using nlohmann::json;

// A RunFn stand-in: runs for `duration_ms` (and while the gate is closed), reports progress every
// 10 ms, writes the files the API serves, honours the cancel flag. Called from worker threads.
class FakeRunner {
 public:
  std::atomic<int> duration_ms{30};
  std::atomic<bool> fail{false};
  std::atomic<bool> frames{true};

  void close_gate() {
    std::lock_guard<std::mutex> l(mu_);
    gate_open_ = false;
  }
  void open_gate() {
    {
      std::lock_guard<std::mutex> l(mu_);
      gate_open_ = true;
    }
    cv_.notify_all();
  }
  std::vector<std::string> started() {
    std::lock_guard<std::mutex> l(mu_);
    return started_;
  }
  std::vector<bool> resumes() {
    std::lock_guard<std::mutex> l(mu_);
    return resumes_;
  }
  // Waits until `n` jobs have started.
  bool wait_started(size_t n, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    std::unique_lock<std::mutex> l(mu_);
    return cv_.wait_for(l, timeout, [&] { return started_.size() >= n; });
  }

  server::RunFn fn() {
    return [this](const json& job, const api::RunOptions& o, const api::RunCallbacks& cb) {
      return run(job, o, cb);
    };
  }

 private:
  static void write(const fs::path& p, const std::string& s) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << s;
  }

  api::RunResult run(const json&, const api::RunOptions& o, const api::RunCallbacks& cb) {
    {
      std::lock_guard<std::mutex> l(mu_);
      started_.push_back(fs::path(o.out_dir).filename().string());
      resumes_.push_back(o.resume);
    }
    cv_.notify_all();
    fs::path dir = o.out_dir;
    fs::create_directories(dir);
    auto t0 = std::chrono::steady_clock::now();
    int step = 0;
    for (;;) {
      if (o.cancel && o.cancel->load()) return {api::RunResult::Status::kCancelled, "", nullptr};
      double el = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      bool gate;
      {
        std::lock_guard<std::mutex> l(mu_);
        gate = gate_open_;
      }
      if (gate && el >= duration_ms) break;
      ++step;
      double prog = std::min(0.99, el / std::max(1, duration_ms.load()));
      if (cb.on_progress) {
        cb.on_progress({{"phase", "run"}, {"progress", prog}, {"step", step}, {"time_s", step * 1e-3},
                        {"u_over_h", 0.001 * step}, {"K", 0.5}, {"contacts", 12},
                        {"eta_s", 0.01}, {"particle_steps_per_s", 1000.0}});
      }
      if (frames && step == 1) {
        for (const char* f : {"rotation", "void_ratio", "particles", "contacts"}) {
          write(dir / "frames" / "000000" / (std::string(f) + ".json"), json{{"frame", 0}, {"field", f}}.dump());
          write(dir / "frames" / "000003" / (std::string(f) + ".json"), json{{"frame", 3}, {"field", f}}.dump());
        }
        write(dir / "frames" / "index.json", json::array({{{"frame", 0}, {"u_over_h", 0}, {"step", 0}, {"time", 0}},
                                                          {{"frame", 3}, {"u_over_h", 0.1}, {"step", 3}, {"time", 1}}}).dump());
        if (cb.on_frame) cb.on_frame({{"frame", 3}, {"u_over_h", 0.1}, {"fields", {"rotation"}}});
      }
      std::unique_lock<std::mutex> l(mu_);
      cv_.wait_for(l, std::chrono::milliseconds(10));
    }
    write(dir / "series.json", json{{"columns", {"step"}}, {"units", {"1"}}, {"rows", {{1}}}}.dump());
    if (fail) return {api::RunResult::Status::kFailed, "the packing blew up: lower the time step", nullptr};
    write(dir / "result.h5", "HDF5 fake");
    write(dir / "result.xdmf", "<Xdmf/>");
    return {api::RunResult::Status::kSucceeded, "", json{{"steps", step}, {"particles", 50}}};
  }

  std::mutex mu_;
  std::condition_variable cv_;
  bool gate_open_ = true;
  std::vector<std::string> started_;
  std::vector<bool> resumes_;
};

using demd_test::make_temp_dir;

// A small valid job for the real schema.
inline json tiny_job() { return json{{"scene", "box_settle"}, {"params", {{"count", 50}}}}; }

struct TestDaemon {
  fs::path dir;
  server::DaemonOptions opt;
  std::unique_ptr<server::Daemon> d;
  std::unique_ptr<httplib::Client> cli;

  explicit TestDaemon(server::RunFn run, std::function<void(server::DaemonOptions&)> tweak = nullptr,
                      fs::path data = {}) {
    dir = data.empty() ? make_temp_dir("test") : data;
    opt.port = 0;
    opt.data_dir = (dir / "data").string();
    opt.web_dir = (dir / "web").string();
    opt.workers = 1;
    opt.threads_per_job = 1;
    opt.sse_keepalive_ms = 200;
    fs::create_directories(dir / "web" / "js");
    std::ofstream(dir / "web" / "index.html") << "<!doctype html><title>demd</title>";
    std::ofstream(dir / "web" / "js" / "app.js") << "console.log('demd');";
    std::ofstream(dir / "secret.txt") << "top secret";
    if (tweak) tweak(opt);
    d = std::make_unique<server::Daemon>(opt, std::move(run));
    std::string err;
    if (!d->start(&err)) throw std::runtime_error("daemon did not start: " + err);
    cli = client();
  }
  std::unique_ptr<httplib::Client> client() const {
    auto c = std::make_unique<httplib::Client>("127.0.0.1", d->port());
    c->set_read_timeout(20, 0);
    if (!opt.token.empty()) c->set_bearer_token_auth(opt.token);
    return c;
  }
  ~TestDaemon() {
    d.reset();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }

  // POST /api/v1/jobs; returns the id (fails the test on anything but 201).
  std::string submit(const json& job = tiny_job()) {
    auto res = cli->Post("/api/v1/jobs", job.dump(), "application/json");
    EXPECT_TRUE(res);
    if (!res) return "";
    EXPECT_EQ(res->status, 201) << res->body;
    return json::parse(res->body).value("id", "");
  }
  json get_job(const std::string& id) {
    auto res = cli->Get(("/api/v1/jobs/" + id).c_str());
    if (!res || res->status != 200) return nullptr;
    return json::parse(res->body);
  }
  // Polls until the job's state is `state` (or any terminal one when state is "terminal").
  json wait_state(const std::string& id, const std::string& state,
                  std::chrono::milliseconds timeout = std::chrono::seconds(20)) {
    auto end = std::chrono::steady_clock::now() + timeout;
    json j;
    while (std::chrono::steady_clock::now() < end) {
      j = get_job(id);
      std::string s = j.is_object() ? j.value("state", "") : "";
      if (s == state || (state == "terminal" && (s == "succeeded" || s == "failed" || s == "cancelled"))) return j;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ADD_FAILURE() << "job " << id << " never reached " << state << ": " << j.dump();
    return j;
  }
};

// Checks an RFC 9457 body and returns it.
inline json expect_problem(const httplib::Result& res, int status) {
  EXPECT_TRUE(res);
  if (!res) return nullptr;
  EXPECT_EQ(res->status, status) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/problem+json");
  json p = json::parse(res->body, nullptr, false);
  EXPECT_TRUE(p.is_object()) << res->body;
  if (!p.is_object()) return nullptr;
  EXPECT_EQ(p.value("status", 0), status);
  EXPECT_TRUE(p.contains("type"));
  EXPECT_TRUE(p.contains("title"));
  EXPECT_TRUE(p.contains("detail"));
  return p;
}

}  // namespace testing_server
