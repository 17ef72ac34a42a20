// hostile_test.cc: a real daemon (real api::run_job) in-process, fed malformed and oversized
// requests while a job runs: each gets the right problem+json answer (400/413/422), the running
// job still succeeds, and the per-job limits (grains, wall time, the stability guard) fail that
// job alone (docs/stability.md).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <string>
#include <thread>

#include "tests/server/test_daemon.h"

namespace {
using namespace testing_server;

#ifndef DEMD_SERVER_API_STUB

// ~1 s of engine time on one core: 100 soft grains settling.
json running_job(double duration = 0.5) {
  return {{"scene", "box_settle"},
          {"params", {{"count", 100}, {"duration", duration}, {"material", {{"E_c", 1e7}}}}}};
}

httplib::Result post(TestDaemon& t, const std::string& body) {
  return t.cli->Post("/api/v1/jobs", body, "application/json");
}

// Sends a raw HTTP request over a socket, the body one byte at a time with `gap_ms` between
// bytes; returns the raw response.
std::string slow_post(int port, const std::string& body, int gap_ms) {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) { ::close(fd); return ""; }
  const std::string head = "POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                           "Connection: close\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n";
  (void)::send(fd, head.data(), head.size(), MSG_NOSIGNAL);
  for (char c : body) {
    (void)::send(fd, &c, 1, MSG_NOSIGNAL);
    std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms));
  }
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) out.append(buf, static_cast<size_t>(n));
  ::close(fd);
  return out;
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// The pointers of a 422 problem's errors.
std::string pointers(const json& p) {
  std::string s;
  if (p.is_object() && p.contains("errors"))
    for (const auto& e : p["errors"]) s += e.value("pointer", "?") + " ";
  return s;
}

TEST(Hostile, MalformedAndOversizedRequestsLeaveARunningJobAlone) {
  TestDaemon t(nullptr, [](server::DaemonOptions& o) {
    o.workers = 1;
    o.max_particles = 5000;
  });
  const std::string id = t.submit(running_job());
  t.wait_state(id, "running");

  // truncated JSON
  json p = expect_problem(post(t, R"({"scene":"box_settle","params":{"count":)"), 400);
  EXPECT_TRUE(has(p.value("type", ""), "malformed-json"));
  expect_problem(post(t, ""), 400);
  // NaN / Infinity literals are not JSON
  expect_problem(post(t, R"({"scene":"box_settle","params":{"duration":NaN}})"), 400);
  expect_problem(post(t, R"({"scene":"box_settle","params":{"duration":Infinity}})"), 400);
  // invalid UTF-8 inside a string, and a lone surrogate escape
  expect_problem(post(t, "{\"scene\":\"box_\xff\xfe\"}"), 400);
  expect_problem(post(t, R"({"scene":"\ud800"})"), 400);
  // deep nesting: bare, and inside a job
  expect_problem(post(t, std::string(100000, '[') + std::string(100000, ']')), 400);
  expect_problem(post(t, std::string(100000, '[')), 400);
  p = expect_problem(post(t, R"({"scene":"box_settle","x":)" + std::string(100000, '[') +
                                 std::string(100000, ']') + "}"), 400);
  EXPECT_TRUE(has(p.value("detail", ""), "at most 64 levels")) << p.dump();
  // over --max-body (1 MiB)
  expect_problem(post(t, R"({"scene":"box_settle","pad":")" + std::string(1 << 21, 'a') + "\"}"), 413);

  // wrong types
  p = expect_problem(post(t, R"({"scene":5})"), 422);
  EXPECT_EQ(pointers(p), "/scene ");
  p = expect_problem(post(t, R"({"scene":"box_settle","params":{"count":"many","planar":1,"box":"big"}})"), 422);
  EXPECT_TRUE(has(pointers(p), "/params/count ")) << p.dump();
  EXPECT_TRUE(has(pointers(p), "/params/planar ")) << p.dump();
  EXPECT_TRUE(has(pointers(p), "/params/box ")) << p.dump();
  p = expect_problem(post(t, R"({"scene":"box_settle","params":[1,2],"numerics":"fast"})"), 422);
  EXPECT_TRUE(has(pointers(p), "/params ")) << p.dump();
  expect_problem(post(t, "[1,2,3]"), 422);
  expect_problem(post(t, "\"box_settle\""), 422);
  expect_problem(post(t, R"({"scene":"box_settle","priority":"high"})"), 422);
  // a short box array (fuzzer finding: heap read past the array)
  p = expect_problem(post(t, R"({"scene":"box_settle","params":{"box":[0.05]}})"), 422);
  EXPECT_EQ(pointers(p), "/params/box ");
  // huge arrays: 200000 frame times (~1 MB would be 413; this is under it)
  {
    std::string arr = "[0.1";
    for (int k = 1; k < 150000; ++k) arr += ",0.1";
    arr += "]";
    p = expect_problem(post(t, R"({"scene":"box_settle","output":{"frames_at":)" + arr + "}}"), 422);
    EXPECT_TRUE(has(p.dump(), "at most 1000 elements")) << p.value("detail", "");
  }
  // extreme numbers
  p = expect_problem(post(t, R"({"scene":"box_settle","params":{"duration":1e308,"r_min":-1e308,"count":1e300}})"), 422);
  EXPECT_TRUE(has(pointers(p), "/params/duration ")) << p.dump();
  EXPECT_TRUE(has(pointers(p), "/params/r_min ")) << p.dump();
  EXPECT_TRUE(has(pointers(p), "/params/count ")) << p.dump();
  {
    auto res = post(t, R"({"scene":"box_settle","params":{"duration":1e999}})");  // overflows a double
    ASSERT_TRUE(res);
    EXPECT_TRUE(res->status == 400 || res->status == 422) << res->status << " " << res->body;
    EXPECT_FALSE(has(res->body, "nan") || has(res->body, "inf\"")) << res->body;
  }
  p = expect_problem(post(t, R"({"scene":"box_settle","params":{"count":18446744073709551616}})"), 422);
  // unknown fields
  p = expect_problem(post(t, R"({"scene":"box_settle","bogus":1,"params":{"bogus":{"deep":[1]}}})"), 422);
  EXPECT_TRUE(has(pointers(p), "/bogus ")) << p.dump();
  EXPECT_TRUE(has(pointers(p), "/params/bogus ")) << p.dump();
  // physically impossible jobs: dt above the estimate, grains larger than the box, no stiffness
  p = expect_problem(post(t, R"({"scene":"box_settle","numerics":{"dt":0.001}})"), 422);
  EXPECT_TRUE(has(p.dump(), "stable estimate")) << p.dump();
  p = expect_problem(post(t, R"({"scene":"box_settle","params":{"r_max":0.01,"box":[0.01,0.1,0.05]}})"), 422);
  EXPECT_TRUE(has(pointers(p), "/params/box/0 ")) << p.dump();
  p = expect_problem(post(t, R"({"scene":"box_settle","params":{"material":{"E_c":0}}})"), 422);
  EXPECT_TRUE(has(p.dump(), "(0, 1e+13] Pa")) << p.dump();
  // over --max-particles: the job is refused, nothing is queued
  p = expect_problem(post(t, R"({"scene":"box_settle","params":{"count":6000}})"), 422);
  EXPECT_TRUE(has(p.value("type", ""), "limits-exceeded")) << p.dump();
  EXPECT_TRUE(has(p.dump(), "limit of 5000 grains")) << p.dump();

  // a slow client, byte by byte: a malformed body gets its 400, an over-limit one its 422
  std::string raw = slow_post(t.d->port(), R"({"scene":"box_settle","params":{"count":)", 5);
  EXPECT_TRUE(has(raw, "HTTP/1.1 400")) << raw;
  EXPECT_TRUE(has(raw, "application/problem+json")) << raw;
  raw = slow_post(t.d->port(), R"({"scene":"box_settle","params":{"count":9999}})", 5);
  EXPECT_TRUE(has(raw, "HTTP/1.1 422")) << raw;
  // a client that announces more than it sends and hangs up: no answer owed, no harm done
  {
    int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(t.d->port()));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    const std::string req = "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Length: 500\r\n\r\n{\"scene\"";
    (void)::send(fd, req.data(), req.size(), MSG_NOSIGNAL);
    ::close(fd);
  }

  // the running job was untouched and succeeds; nothing else was queued
  json j = t.wait_state(id, "terminal", std::chrono::seconds(60));
  EXPECT_EQ(j.value("state", ""), "succeeded") << j.dump();
  auto list = t.cli->Get("/api/v1/jobs");
  ASSERT_TRUE(list);
  json l = json::parse(list->body, nullptr, false);
  const json& items = l.is_object() && l.contains("jobs") ? l["jobs"] : l;
  EXPECT_EQ(items.size(), 1u) << list->body.substr(0, 400);
  EXPECT_EQ(t.cli->Get("/api/v1/health")->status, 200);
}

TEST(Hostile, TimeoutAndInstabilityFailThatJobAlone) {
  TestDaemon t(nullptr, [](server::DaemonOptions& o) {
    o.workers = 3;
    o.job_timeout_s = 1.5;
  });
  // runs far longer than the limit
  const std::string slow = t.submit(running_job(1000));
  // too soft for its own weight: the guard stops it (overlap)
  const std::string soft = t.submit({{"scene", "box_settle"},
                                     {"params", {{"count", 200}, {"duration", 0.5}, {"material", {{"E_c", 1e3}}}}}});
  // an ordinary job beside them
  const std::string ok = t.submit(running_job(0.1));
  json js = t.wait_state(soft, "terminal", std::chrono::seconds(60));
  EXPECT_EQ(js.value("state", ""), "failed") << js.dump();
  const std::string err = js.value("error", "");
  EXPECT_TRUE(has(err, "unstable at step")) << err;
  EXPECT_TRUE(has(err, "reduce numerics.dt")) << err;
  EXPECT_FALSE(has(js.dump(), "NaN") || has(js.dump(), "nan,")) << js.dump();
  json jo = t.wait_state(ok, "terminal", std::chrono::seconds(60));
  EXPECT_EQ(jo.value("state", ""), "succeeded") << jo.dump();
  json jt = t.wait_state(slow, "terminal", std::chrono::seconds(60));
  EXPECT_EQ(jt.value("state", ""), "failed") << jt.dump();
  EXPECT_TRUE(has(jt.value("error", ""), "--job-timeout-s")) << jt.dump();
}

#endif  // DEMD_SERVER_API_STUB

}  // namespace
