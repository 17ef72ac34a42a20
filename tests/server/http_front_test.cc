// The daemon's HTTP front under hostile clients: header deadline and size, bodies refused before
// they are read, a cap on event streams, a stop that does not wait for slow clients, one daemon
// per data folder, and no cross-site or rebinding request that changes anything.
#include "server/http_front.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/test_daemon.h"

using namespace testing_server;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

int connect_to(int port) {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void send_all(int fd, const std::string& s) { (void)::send(fd, s.data(), s.size(), MSG_NOSIGNAL); }

// Reads until the peer closes or `timeout` passes.
std::string read_until_closed(int fd, std::chrono::milliseconds timeout) {
  std::string out;
  const auto end = Clock::now() + timeout;
  char buf[4096];
  while (Clock::now() < end) {
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, 50) <= 0) continue;
    ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<size_t>(n));
  }
  return out;
}

// One request on its own connection; the raw response.
std::string raw_request(int port, const std::string& req,
                        std::chrono::milliseconds timeout = std::chrono::seconds(5)) {
  int fd = connect_to(port);
  if (fd < 0) return "";
  send_all(fd, req);
  std::string out = read_until_closed(fd, timeout);
  ::close(fd);
  return out;
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

server::FrontLimits small_limits() {
  server::FrontLimits l;
  l.max_header_bytes = 1000;
  l.max_body = 5000;
  return l;
}

}  // namespace

TEST(HttpFront, JudgesTheHeaderBlock) {
  const auto L = small_limits();
  auto j = [&](const std::string& s) { return server::judge_header(s.data(), s.size(), L); };
  EXPECT_EQ(j("GET / HTTP/1.1\r\nHost: a\r\n").kind, server::HeaderVerdict::kIncomplete);
  auto ok = j("POST /x HTTP/1.1\r\nHost: a\r\nContent-Length: 12\r\n\r\n{\"a\":");
  EXPECT_EQ(ok.kind, server::HeaderVerdict::kOk);
  EXPECT_EQ(ok.content_length, 12u);
  EXPECT_EQ(ok.header_bytes, std::string("POST /x HTTP/1.1\r\nHost: a\r\nContent-Length: 12\r\n\r\n").size());
  EXPECT_EQ(j("GET / HTTP/1.1\r\n\r\n").kind, server::HeaderVerdict::kOk);
  EXPECT_EQ(j("POST /x HTTP/1.1\r\nHost: a\r\n\r\n").kind, server::HeaderVerdict::kNoLength);
  EXPECT_EQ(j("POST /x HTTP/1.1\r\nContent-Length: 0\r\n\r\n").kind, server::HeaderVerdict::kOk);
  EXPECT_EQ(j("POST / HTTP/1.1\r\ntransfer-ENCODING: chunked\r\n\r\n").kind, server::HeaderVerdict::kChunked);
  EXPECT_EQ(j("POST / HTTP/1.1\r\nContent-Length: 5001\r\n\r\n").kind, server::HeaderVerdict::kBodyTooLarge);
  EXPECT_EQ(j("POST / HTTP/1.1\r\nContent-Length: 99999999999999999999999\r\n\r\n").kind,
            server::HeaderVerdict::kBodyTooLarge);
  EXPECT_EQ(j("POST / HTTP/1.1\r\nContent-Length: 1x\r\n\r\n").kind, server::HeaderVerdict::kBadLength);
  EXPECT_EQ(j("POST / HTTP/1.1\r\nContent-Length: 1\r\nContent-Length: 2\r\n\r\n").kind,
            server::HeaderVerdict::kBadLength);
  EXPECT_EQ(j("POST / HTTP/1.1\r\nContent-Encoding: gzip\r\nContent-Length: 9\r\n\r\n").kind,
            server::HeaderVerdict::kEncoded);
  auto big = small_limits();
  big.max_header_bytes = 100000;
  const std::string long_line = "GET / HTTP/1.1\r\nX: " + std::string(9000, 'a') + "\r\n\r\n";
  EXPECT_EQ(server::judge_header(long_line.data(), long_line.size(), big).kind, server::HeaderVerdict::kTooLarge);
  EXPECT_EQ(j("GET / HTTP/1.1\r\nX: " + std::string(2000, 'a')).kind, server::HeaderVerdict::kTooLarge);
  EXPECT_EQ(j("GET / HTTP/1.1\r\nX: " + std::string(2000, 'a') + "\r\n\r\n").kind,
            server::HeaderVerdict::kTooLarge);
}

TEST(HttpFront, OversizedAndChunkedRequestsAreRefusedBeforeTheirBody) {
  FakeRunner fake;
  TestDaemon t(fake.fn(), [](server::DaemonOptions& o) {
    o.max_body = 4096;
    o.max_packing_bytes = 4096;
  });
  const int port = t.d->port();
  // a chunked body: 411, whatever it would have grown to
  std::string r = raw_request(port, "POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                                    "Content-Type: application/json\r\nTransfer-Encoding: chunked\r\n\r\n"
                                    "10000\r\n" + std::string(1000, 'a'));
  EXPECT_TRUE(has(r, "HTTP/1.1 411")) << r;
  EXPECT_TRUE(has(r, "application/problem+json")) << r;
  // a length over the limit: 413 at once, the body never sent
  auto t0 = Clock::now();
  r = raw_request(port, "POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                        "Content-Type: application/json\r\nContent-Length: 700000000\r\n\r\n");
  EXPECT_TRUE(has(r, "HTTP/1.1 413")) << r;
  EXPECT_TRUE(has(r, "at most 4096")) << r;
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(2));
  // 40 KB of headers: 431
  r = raw_request(port, "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: " +
                            std::string(40000, 'p') + "\r\n\r\n");
  EXPECT_TRUE(has(r, "HTTP/1.1 431")) << r.substr(0, 200);
  // one 8.5 KB header line (under the total): 431 too, not httplib's bare 400
  r = raw_request(port, "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Pad: " +
                            std::string(8500, 'p') + "\r\n\r\n");
  EXPECT_TRUE(has(r, "HTTP/1.1 431")) << r.substr(0, 200);
  // a gzip body: 415 (its inflated size is not bounded by its length)
  r = raw_request(port, "POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                        "Content-Encoding: gzip\r\nContent-Length: 4\r\n\r\nabcd");
  EXPECT_TRUE(has(r, "HTTP/1.1 415")) << r;
  // a request line httplib cannot parse: a 400 that says so
  r = raw_request(port, "NONSENSE\r\n\r\n");
  EXPECT_TRUE(has(r, "HTTP/1.1 400")) << r;
  EXPECT_TRUE(has(r, "could not be parsed")) << r;
  // a request that is fine is answered, with keep-alive for the next on the same connection
  int fd = connect_to(port);
  send_all(fd, "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
               "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  r = read_until_closed(fd, std::chrono::seconds(5));
  ::close(fd);
  size_t first = r.find("HTTP/1.1 200");
  ASSERT_NE(first, std::string::npos) << r;
  EXPECT_NE(r.find("HTTP/1.1 200", first + 1), std::string::npos) << r;
}

// Clients that trickle their headers and 40 event streams: health still answers at once, the
// streams past the cap get 503 with Retry-After, the tricklers get 408 within the deadline, and
// the daemon stops in well under the deadline.
TEST(HttpFront, SlowClientsAndStreamsDoNotFreezeTheDaemon) {
  FakeRunner fake;
  auto t = std::make_unique<TestDaemon>(fake.fn(), [](server::DaemonOptions& o) {
    o.http_threads = 64;
    o.max_streams = 8;
    o.header_deadline_ms = 3000;
  });
  const int port = t->d->port();
  std::vector<int> streams, tricklers;
  int refused_streams = 0;
  for (int i = 0; i < 12; ++i) {
    int fd = connect_to(port);
    ASSERT_GE(fd, 0);
    send_all(fd, "GET /api/v1/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    streams.push_back(fd);
  }
  for (int fd : streams) {
    pollfd p{fd, POLLIN, 0};
    ASSERT_GT(poll(&p, 1, 3000), 0);
    char buf[2048];
    ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    std::string head(buf, n > 0 ? static_cast<size_t>(n) : 0);
    if (has(head, "HTTP/1.1 503")) {
      ++refused_streams;
      EXPECT_TRUE(has(head, "Retry-After: 5")) << head;
    }
  }
  EXPECT_EQ(refused_streams, 4);
  for (int i = 0; i < 70; ++i) {
    int fd = connect_to(port);
    ASSERT_GE(fd, 0);
    send_all(fd, "GET /api/v1/health HTTP/1.1\r\nHost: 1");  // and never the rest
    tricklers.push_back(fd);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  auto t0 = Clock::now();
  auto h = t->client()->Get("/api/v1/health");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(3));
  auto sub = t->cli->Post("/api/v1/jobs", tiny_job().dump(), "application/json");
  ASSERT_TRUE(sub);
  EXPECT_EQ(sub->status, 201);
  // a trickler is cut off with 408 within the deadline (a shorter one: the pool is busy)
  std::string r = read_until_closed(tricklers[0], std::chrono::seconds(5));
  EXPECT_TRUE(has(r, "HTTP/1.1 408")) << r;
  for (int i = 1; i < 70; ++i) send_all(tricklers[i], "2");  // still trickling
  t0 = Clock::now();
  t.reset();  // stop: streams end, tricklers are closed
  EXPECT_LT(Clock::now() - t0, std::chrono::seconds(3));
  for (int fd : streams) ::close(fd);
  for (int fd : tricklers) ::close(fd);
}

TEST(HttpFront, OneDaemonPerDataFolder) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  server::DaemonOptions o = t.opt;
  o.port = 0;
  server::Daemon second(o, fake.fn());
  std::string err;
  EXPECT_FALSE(second.start(&err));
  EXPECT_TRUE(has(err, "another demd (pid " + std::to_string(getpid()) + ")")) << err;
  EXPECT_TRUE(has(err, o.data_dir)) << err;
  // the first one is undisturbed
  EXPECT_EQ(t.cli->Get("/api/v1/health")->status, 200);
}

TEST(HttpFront, LockIsReleasedAtStop) {
  FakeRunner fake;
  TestDaemon first(fake.fn());
  server::DaemonOptions o = first.opt;
  first.d->stop();
  server::Daemon again(o, fake.fn());
  std::string err;
  EXPECT_TRUE(again.start(&err)) << err;
}

// A page of another site, in the user's browser, must not change the daemon: not by a form or a
// fetch (Origin), and not through DNS rebinding (Host).
TEST(HttpFront, CrossSiteAndRebindingRequestsAreRefused) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  auto post = [&](httplib::Headers h, const std::string& type) {
    return t.cli->Post("/api/v1/jobs", h, tiny_job().dump(), type.c_str());
  };
  json p = expect_problem(post({{"Origin", "http://evil.example"}}, "application/json"), 403);
  EXPECT_TRUE(has(p.value("detail", ""), "evil.example"));
  expect_problem(post({{"Origin", "null"}}, "application/json"), 403);
  expect_problem(post({{"Sec-Fetch-Site", "cross-site"}}, "application/json"), 403);
  expect_problem(post({}, "text/plain"), 415);
  expect_problem(post({}, "application/x-www-form-urlencoded"), 415);
  // a rebinding page sends its own name as Host; reads are refused too
  httplib::Headers evil_host = {{"Host", "evil.example:" + std::to_string(t.d->port())}};
  expect_problem(post(evil_host, "application/json"), 421);
  expect_problem(t.cli->Get("/api/v1/jobs", evil_host), 421);
  auto page = t.cli->Get("/", evil_host);
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 421);
  // the console's own requests, and tools that send no Origin, go through
  auto own = post({{"Origin", "http://127.0.0.1:" + std::to_string(t.d->port())}}, "application/json");
  ASSERT_TRUE(own);
  EXPECT_EQ(own->status, 201) << own->body;
  auto local = post({{"Host", "localhost:" + std::to_string(t.d->port())}}, "application/json; charset=utf-8");
  ASSERT_TRUE(local);
  EXPECT_EQ(local->status, 201) << local->body;
  auto retry_evil = t.cli->Post("/api/v1/jobs/x/retry", {{"Origin", "http://evil.example"}}, "", "text/plain");
  ASSERT_TRUE(retry_evil);
  EXPECT_EQ(retry_evil->status, 403);
}

TEST(HttpFront, AllowHostAddsAName) {
  FakeRunner fake;
  TestDaemon t(fake.fn(), [](server::DaemonOptions& o) { o.allowed_hosts = {"demd.lab.example"}; });
  auto r = t.cli->Get("/api/v1/health", {{"Host", "demd.lab.example:8080"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  r = t.cli->Get("/api/v1/health", {{"Host", "other.example"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 421);
}

TEST(HttpFront, LoopbackMeansAnAddressNotAPrefix) {
  EXPECT_TRUE(server::is_loopback("127.0.0.1"));
  EXPECT_TRUE(server::is_loopback("127.8.9.10"));
  EXPECT_TRUE(server::is_loopback("::1"));
  EXPECT_TRUE(server::is_loopback("localhost"));
  EXPECT_FALSE(server::is_loopback("127.0.0.1.example.com"));
  EXPECT_FALSE(server::is_loopback("127.example.com"));
  EXPECT_FALSE(server::is_loopback("0.0.0.0"));
  EXPECT_FALSE(server::is_loopback("128.0.0.1"));
  server::DaemonOptions o;
  o.port = 0;
  o.host = "127.0.0.1.example.com";
  o.data_dir = (make_temp_dir("nonloop") / "data").string();
  server::Daemon d(o, nullptr);
  std::string err;
  EXPECT_FALSE(d.start(&err));
  EXPECT_TRUE(has(err, "without --token-file")) << err;
  fs::remove_all(fs::path(o.data_dir).parent_path());
}
