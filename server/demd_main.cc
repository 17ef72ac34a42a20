// demd: the job daemon. See daemon.h for the options and docs/api.md for the HTTP API.
#include <malloc.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "server/daemon.h"

namespace {
std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) { g_signal = sig; }
}  // namespace

int main(int argc, char** argv) {
  // glibc gives each thread that allocates an arena of its own and keeps what is freed there:
  // with 64 HTTP threads, each answering a large job list once, the daemon grew to hundreds of
  // MB that it never used again. A few arenas shared by all threads keep it near its working set
  // (bench/hostile/tries.py --only listing); the engine does not allocate in its step. An
  // operator's MALLOC_ARENA_MAX wins (glibc reads it itself).
  if (!std::getenv("MALLOC_ARENA_MAX")) mallopt(M_ARENA_MAX, 4);
  server::DaemonOptions opt;
  std::string err = server::parse_daemon_args(argc, argv, &opt);
  if (err == "help") {
    std::fputs(server::daemon_usage().c_str(), stdout);
    return 0;
  }
  if (!err.empty()) {
    std::fprintf(stderr, "demd: %s\n%s", err.c_str(), server::daemon_usage().c_str());
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  server::Daemon daemon(opt);
  if (!daemon.start(&err)) {
    std::fprintf(stderr, "demd: %s\n", err.c_str());
    return 1;
  }
  while (g_signal == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::fprintf(stderr, "demd: signal %d, shutting down (running jobs will resume at next start)\n",
               g_signal.load());
  // A second signal during shutdown exits at once.
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  daemon.stop();
  return 0;
}
