// The HTTP handlers as plain functions (no sockets, no httplib): request struct in, response
// struct out, with a fake runner behind the queue.
#include <gtest/gtest.h>

#include "server/http_api.h"
#include "tests/server/test_daemon.h"

using namespace testing_server;
using nlohmann::json;

namespace {
struct Plain {
  fs::path dir = make_temp_dir("plain");
  FakeRunner fake;
  server::JobStore store{(dir / "demd.sqlite").string()};
  server::EventBus bus;
  server::JobQueue queue;
  server::Api api;
  static server::QueueConfig qc(const fs::path& d) {
    server::QueueConfig c;
    c.data_dir = d.string();
    return c;
  }
  static server::ApiConfig ac() {
    server::ApiConfig c;
    c.sse_keepalive = std::chrono::milliseconds(50);
    c.max_body = 4096;
    return c;
  }
  Plain() : queue(qc(dir), store, bus, fake.fn()), api(ac(), store, queue, bus) {
    fake.duration_ms = 20;
    queue.start();
  }
  ~Plain() {
    queue.shutdown();
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  server::HttpResponse call(const std::string& method, const std::string& path, const std::string& body = "",
                            std::map<std::string, std::string> headers = {}) {
    server::HttpRequest r;
    r.method = method;
    auto q = path.find('?');
    r.path = path.substr(0, q);
    if (q != std::string::npos) {
      std::string qs = path.substr(q + 1);
      auto eq = qs.find('=');
      r.query.emplace(qs.substr(0, eq), qs.substr(eq + 1));
    }
    r.body = body;
    if (method == "POST") r.headers["Content-Type"] = "application/json";  // as every client sends
    for (auto& [k, v] : headers) r.headers[k] = v;
    return api.handle(r);
  }
};
}  // namespace

TEST(Handlers, SubmitGetListCancelWithoutSockets) {
  Plain p;
  auto res = p.call("POST", "/api/v1/jobs", tiny_job().dump(), {{"idempotency-key", "k"}});
  ASSERT_EQ(res.status, 201) << res.body;
  std::string id = res.json()["id"];
  EXPECT_EQ(res.header("location"), "/api/v1/jobs/" + id);
  EXPECT_EQ(p.call("POST", "/api/v1/jobs", tiny_job().dump(), {{"Idempotency-Key", "k"}}).json()["id"], id);
  EXPECT_EQ(p.call("GET", "/api/v1/jobs/" + id).status, 200);
  EXPECT_EQ(p.call("GET", "/api/v1/jobs?limit=1").json()["jobs"].size(), 1u);
  auto big = p.call("POST", "/api/v1/jobs", std::string(5000, ' '));
  EXPECT_EQ(big.status, 413);
  EXPECT_EQ(big.content_type, "application/problem+json");
  EXPECT_NE(big.json()["detail"].get<std::string>().find("4096"), std::string::npos);
  // Wait for the end, then the job's event stream through a fake sink.
  auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (p.call("GET", "/api/v1/jobs/" + id).json()["state"] != "succeeded" && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  auto ev = p.call("GET", "/api/v1/jobs/" + id + "/events");
  ASSERT_TRUE(ev.stream);
  EXPECT_EQ(ev.content_type, "text/event-stream");
  std::string text;
  server::StreamSink sink{[&](const std::string& s) { text += s; return true; }, [] { return true; }};
  ev.stream(sink);  // returns: the job has ended
  EXPECT_NE(text.find("event: state"), std::string::npos);
  EXPECT_NE(text.find("\"succeeded\""), std::string::npos);
  EXPECT_EQ(p.call("DELETE", "/api/v1/jobs/" + id).status, 409);
  EXPECT_EQ(p.call("GET", "/api/v1/jobs/" + id + "/fields/particles?frame=3").status, 200);
  EXPECT_EQ(p.call("PATCH", "/api/v1/jobs/" + id).status, 405);
  // A stream whose client is gone ends at once.
  auto g = p.call("GET", "/api/v1/events");
  server::StreamSink dead{[](const std::string&) { return false; }, [] { return false; }};
  g.stream(dead);
  // a stream's slot is held until its response is dropped (streamed or not)
  EXPECT_EQ(p.api.open_streams(), 2);
  ev = {};
  g = {};
  EXPECT_EQ(p.api.open_streams(), 0);
}

// A client whose Last-Event-ID is older than the ring's oldest event is told how many it
// missed ("gap"), then gets what is kept, instead of a silent hole.
TEST(Handlers, StreamBehindTheRingGetsAGapEvent) {
  fs::path dir = make_temp_dir("gap");
  FakeRunner fake;
  server::JobStore store{(dir / "demd.sqlite").string()};
  server::EventBus bus{5, 1000};
  server::QueueConfig qc;
  qc.data_dir = dir.string();
  server::JobQueue queue(qc, store, bus, fake.fn());
  server::Api api(server::ApiConfig{}, store, queue, bus);
  for (int i = 0; i < 20; ++i) bus.publish("progress", "j", {{"step", i}});  // ids 1001..1020
  server::HttpRequest r;
  r.path = "/api/v1/events";
  r.headers["Last-Event-ID"] = "1003";
  auto res = api.handle(r);
  ASSERT_TRUE(res.stream);
  std::string text;
  server::StreamSink sink{[&](const std::string& s) { text += s; return true; },
                          [&] { return text.find("id: 1020\n") == std::string::npos; }};
  res.stream(sink);
  const auto gap = text.find("event: gap\ndata: ");
  ASSERT_NE(gap, std::string::npos) << text;
  const json g = json::parse(text.substr(gap + 17, text.find('\n', gap + 17) - gap - 17));
  EXPECT_EQ(g["after"], 1003);
  EXPECT_EQ(g["next"], 1016);  // the 5 kept: 1016..1020
  EXPECT_EQ(g["missed"], 12);
  EXPECT_NE(text.find("id: 1016\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("id: 1015\n"), std::string::npos) << text;
  // a client that is not behind gets no gap
  r.headers["Last-Event-ID"] = "1017";
  auto ok = api.handle(r);
  text.clear();
  ok.stream(sink);
  EXPECT_EQ(text.find("event: gap"), std::string::npos) << text;
  EXPECT_NE(text.find("id: 1018\n"), std::string::npos) << text;
  fs::remove_all(dir);
}
