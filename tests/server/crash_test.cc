// Crash recovery with the real binary: start demd as a subprocess, kill -9 it while a job runs,
// start it again on the same data folder: every job reaches a terminal state. Then SIGTERM must
// end the daemon cleanly within a few seconds.
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "server/job_store.h"
#include "tests/common/temp_dir.h"

#ifndef DEMD_BINARY
#define DEMD_BINARY "demd"
#endif

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

int free_port() {
  int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  int port = ntohs(a.sin_port);
  close(s);
  return port;
}

pid_t start_demd(const fs::path& dir, int port) {
  pid_t pid = fork();
  if (pid == 0) {
    std::string log = (dir / "demd.log").string();
    FILE* f = std::freopen(log.c_str(), "a", stderr);
    (void)f;
    std::string listen = "127.0.0.1:" + std::to_string(port);
    std::string data = (dir / "data").string();
    std::string web = (dir / "web").string();
    execl(DEMD_BINARY, "demd", "--listen", listen.c_str(), "--data", data.c_str(), "--workers", "1",
          "--threads-per-job", "1", "--web", web.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

bool wait_healthy(httplib::Client& c, std::chrono::seconds timeout) {
  auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    auto r = c.Get("/api/v1/health");
    if (r && r->status == 200) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

// Waits for the child to exit; returns its wait status, or -1 after the timeout.
int wait_exit(pid_t pid, std::chrono::milliseconds timeout) {
  auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    int st = 0;
    if (waitpid(pid, &st, WNOHANG) == pid) return st;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return -1;
}

}  // namespace

TEST(CrashRecovery, KillNineMidRunThenRestart) {
  ASSERT_TRUE(fs::exists(DEMD_BINARY)) << DEMD_BINARY;
  fs::path dir = demd_test::make_temp_dir("crash");
  fs::create_directories(dir / "web");
  int port = free_port();
  pid_t pid = start_demd(dir, port);
  httplib::Client c("127.0.0.1", port);
  c.set_read_timeout(20, 0);
  ASSERT_TRUE(wait_healthy(c, std::chrono::seconds(10))) << "demd did not come up";
  std::vector<std::string> ids;
#ifdef DEMD_SERVER_API_STUB
  const int count = 400;  // the stand-in runs 4 ms per particle
#else
  const int count = 200;
#endif
  for (int i = 0; i < 3; ++i) {
    json job{{"scene", "box_settle"}, {"params", {{"count", count}}}};
    auto r = c.Post("/api/v1/jobs", job.dump(), "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201) << r->body;
    ids.push_back(json::parse(r->body)["id"]);
  }
  // Kill as soon as the first job runs.
  auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  std::string seen;
  while (std::chrono::steady_clock::now() < end) {
    auto r = c.Get(("/api/v1/jobs/" + ids[0]).c_str());
    if (r) seen = json::parse(r->body)["state"];
    if (seen != "queued") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  ASSERT_NE(wait_exit(pid, std::chrono::seconds(5)), -1);

  pid = start_demd(dir, port);
  ASSERT_TRUE(wait_healthy(c, std::chrono::seconds(10))) << "demd did not restart";
  end = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  std::vector<json> jobs(ids.size());
  bool all_done = false;
  while (!all_done && std::chrono::steady_clock::now() < end) {
    all_done = true;
    for (size_t i = 0; i < ids.size(); ++i) {
      auto r = c.Get(("/api/v1/jobs/" + ids[i]).c_str());
      ASSERT_TRUE(r);
      jobs[i] = json::parse(r->body);
      std::string s = jobs[i]["state"];
      if (s != "succeeded" && s != "failed" && s != "cancelled") all_done = false;
    }
    if (!all_done) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(all_done);
  for (const auto& j : jobs) EXPECT_EQ(j["state"], "succeeded") << j.dump();
  // Killed while running: requeued at the restart with attempts + 1 (and resumed).
  if (seen == "running") {
    EXPECT_EQ(jobs[0]["attempts"], 2) << jobs[0].dump();
  }

  kill(pid, SIGTERM);
  int st = wait_exit(pid, std::chrono::seconds(5));
  if (st == -1) {
    kill(pid, SIGKILL);
    wait_exit(pid, std::chrono::seconds(5));
  }
  ASSERT_NE(st, -1) << "demd did not stop within 5 s of SIGTERM";
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  std::error_code ec;
  fs::remove_all(dir, ec);
}
