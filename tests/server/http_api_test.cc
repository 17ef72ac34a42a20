// The daemon over real sockets: every route, each error with its problem+json body, idempotency,
// pagination, queue order, cancel/retry, queue-full, auth, static files, SSE.
#include <gtest/gtest.h>

#include <set>

#include "server/client.h"
#include "tests/server/test_daemon.h"

using namespace testing_server;
using nlohmann::json;

TEST(HttpApi, HealthScenesMetrics) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  auto h = t.cli->Get("/api/v1/health");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->status, 200);
  EXPECT_EQ(json::parse(h->body)["status"], "ok");
  auto s = t.cli->Get("/api/v1/scenes");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->status, 200);
  EXPECT_TRUE(json::parse(s->body).contains("scenes"));
  t.submit();
  auto m = t.cli->Get("/api/v1/metrics");
  ASSERT_TRUE(m);
  EXPECT_EQ(m->status, 200);
  EXPECT_NE(m->get_header_value("Content-Type").find("text/plain"), std::string::npos);
  for (const char* k : {"demd_queue_depth", "demd_jobs{state=\"queued\"}", "demd_particle_steps_per_second",
                        "demd_http_requests_total", "demd_queue_capacity"}) {
    EXPECT_NE(m->body.find(k), std::string::npos) << k;
  }
}

TEST(HttpApi, SubmitRunAndServeFiles) {
  FakeRunner fake;
  fake.duration_ms = 200;
  TestDaemon t(fake.fn());
  auto res = t.cli->Post("/api/v1/jobs", tiny_job().dump(), "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 201) << res->body;
  json j = json::parse(res->body);
  std::string id = j["id"];
  EXPECT_EQ(id.size(), 16u);
  EXPECT_EQ(res->get_header_value("Location"), "/api/v1/jobs/" + id);
  EXPECT_EQ(j["state"], "queued");
  EXPECT_EQ(j["attempts"], 1);
  EXPECT_TRUE(j["created_at"].is_string());
  // While running: live progress, no result yet.
  t.wait_state(id, "running");
  ASSERT_TRUE(fake.wait_started(1));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  json running = t.get_job(id);
  EXPECT_TRUE(running["started_at"].is_string());
  auto r404 = t.cli->Get(("/api/v1/jobs/" + id + "/result").c_str());
  expect_problem(r404, 404);
  json done = t.wait_state(id, "succeeded");
  EXPECT_DOUBLE_EQ(done["progress"].get<double>(), 1.0);
  EXPECT_EQ(done["latest"]["contacts"], 12);
  EXPECT_EQ(done["summary"]["particles"], 50);
  EXPECT_TRUE(done["finished_at"].is_string());
  for (const char* k : {"phase", "step", "u_over_h", "eta_s", "error", "priority"}) EXPECT_TRUE(done.contains(k)) << k;

  auto series = t.cli->Get(("/api/v1/jobs/" + id + "/series").c_str());
  ASSERT_TRUE(series);
  EXPECT_EQ(series->status, 200);
  EXPECT_EQ(json::parse(series->body)["columns"][0], "step");
  for (const char* f : {"rotation", "void_ratio", "particles", "contacts"}) {
    auto latest = t.cli->Get(("/api/v1/jobs/" + id + "/fields/" + f).c_str());
    ASSERT_TRUE(latest);
    ASSERT_EQ(latest->status, 200) << latest->body;
    EXPECT_EQ(json::parse(latest->body)["frame"], 3);
    EXPECT_EQ(json::parse(latest->body)["field"], f);
  }
  auto f0 = t.cli->Get(("/api/v1/jobs/" + id + "/fields/rotation?frame=0").c_str());
  ASSERT_TRUE(f0);
  EXPECT_EQ(json::parse(f0->body)["frame"], 0);
  expect_problem(t.cli->Get(("/api/v1/jobs/" + id + "/fields/rotation?frame=7").c_str()), 404);
  expect_problem(t.cli->Get(("/api/v1/jobs/" + id + "/fields/temperature").c_str()), 404);
  expect_problem(t.cli->Get(("/api/v1/jobs/" + id + "/fields/rotation?frame=abc").c_str()), 400);
  auto h5 = t.cli->Get(("/api/v1/jobs/" + id + "/result").c_str());
  ASSERT_TRUE(h5);
  EXPECT_EQ(h5->status, 200);
  EXPECT_EQ(h5->body, "HDF5 fake");
  EXPECT_EQ(h5->get_header_value("Content-Type"), "application/x-hdf5");
  auto xdmf = t.cli->Get(("/api/v1/jobs/" + id + "/result?format=xdmf").c_str());
  ASSERT_TRUE(xdmf);
  EXPECT_EQ(xdmf->body, "<Xdmf/>");
  expect_problem(t.cli->Get(("/api/v1/jobs/" + id + "/result?format=vtk").c_str()), 400);
}

TEST(HttpApi, ErrorsAreProblemJson) {
  FakeRunner fake;
  TestDaemon t(fake.fn(), [](server::DaemonOptions& o) {
    o.max_body = 2000;
    o.max_particles = 10;
  });
  auto bad = t.cli->Post("/api/v1/jobs", "{\"scene\": ", "application/json");
  expect_problem(bad, 400);
  auto invalid = t.cli->Post("/api/v1/jobs", json{{"scene", "no_such_scene"}}.dump(), "application/json");
  json p = expect_problem(invalid, 422);
  ASSERT_TRUE(p.contains("errors"));
  ASSERT_FALSE(p["errors"].empty());
  bool scene_pointer = false;
  for (const auto& e : p["errors"]) {
    EXPECT_TRUE(e.contains("pointer"));
    EXPECT_TRUE(e.contains("message"));
    if (e["pointer"] == "/scene") scene_pointer = true;
  }
  EXPECT_TRUE(scene_pointer) << p.dump();
  json prio = tiny_job();
  prio["priority"] = "high";
  p = expect_problem(t.cli->Post("/api/v1/jobs", prio.dump(), "application/json"), 422);
  EXPECT_EQ(p["errors"][0]["pointer"], "/priority");
  p = expect_problem(t.cli->Post("/api/v1/jobs", "[1,2]", "application/json"), 422);
  // Over the particle limit.
  p = expect_problem(t.cli->Post("/api/v1/jobs", tiny_job().dump(), "application/json"), 422);
  ASSERT_TRUE(p.contains("errors"));
  EXPECT_FALSE(p["errors"].empty());
  // Over the body limit: the limit is stated.
  std::string big = "{\"scene\":\"box_settle\",\"pad\":\"" + std::string(3000, 'x') + "\"}";
  p = expect_problem(t.cli->Post("/api/v1/jobs", big, "application/json"), 413);
  EXPECT_NE(p.value("detail", "").find("2000"), std::string::npos) << p.dump();
  expect_problem(t.cli->Get("/api/v1/jobs/0123456789abcdef"), 404);
  expect_problem(t.cli->Get("/api/v1/nothing"), 404);
  expect_problem(t.cli->Get("/api/v2/jobs"), 404);
  auto m = t.cli->Put("/api/v1/jobs", "{}", "application/json");
  expect_problem(m, 405);
  expect_problem(t.cli->Get("/api/v1/jobs?state=sleeping"), 400);
  expect_problem(t.cli->Get("/api/v1/jobs?limit=0"), 400);
  expect_problem(t.cli->Get("/api/v1/jobs?cursor=xyz"), 400);
}

TEST(HttpApi, IdempotencyKey) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  httplib::Headers h{{"Idempotency-Key", "abc-123"}};
  auto a = t.cli->Post("/api/v1/jobs", h, tiny_job().dump(), "application/json");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->status, 201);
  auto b = t.cli->Post("/api/v1/jobs", h, tiny_job().dump(), "application/json");
  ASSERT_TRUE(b);
  EXPECT_TRUE(b->status == 200 || b->status == 201);
  EXPECT_EQ(json::parse(a->body)["id"], json::parse(b->body)["id"]);
  json other = tiny_job();
  other["params"]["count"] = 60;
  expect_problem(t.cli->Post("/api/v1/jobs", h, other.dump(), "application/json"), 409);
  auto list = t.cli->Get("/api/v1/jobs");
  EXPECT_EQ(json::parse(list->body)["jobs"].size(), 1u);
}

TEST(HttpApi, ListNewestFirstWithPagination) {
  FakeRunner fake;
  fake.close_gate();
  TestDaemon t(fake.fn());
  std::vector<std::string> ids;
  for (int i = 0; i < 7; ++i) ids.push_back(t.submit());
  ASSERT_TRUE(fake.wait_started(1));
  std::vector<std::string> seen;
  std::string cursor;
  int pages = 0;
  for (;;) {
    std::string path = "/api/v1/jobs?limit=3" + (cursor.empty() ? "" : "&cursor=" + cursor);
    auto r = t.cli->Get(path.c_str());
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    json page = json::parse(r->body);
    ++pages;
    for (const auto& j : page["jobs"]) seen.push_back(j["id"]);
    if (page["next_cursor"].is_null()) break;
    cursor = page["next_cursor"];
    ASSERT_LT(pages, 10);
  }
  EXPECT_EQ(pages, 3);
  std::vector<std::string> expect(ids.rbegin(), ids.rend());
  EXPECT_EQ(seen, expect);
  auto q = t.cli->Get("/api/v1/jobs?state=queued");
  json qj = json::parse(q->body);
  EXPECT_EQ(qj["jobs"].size(), 6u);
  for (const auto& j : qj["jobs"]) EXPECT_EQ(j["state"], "queued");
  auto r = t.cli->Get("/api/v1/jobs?state=running");
  EXPECT_EQ(json::parse(r->body)["jobs"].size(), 1u);
  fake.open_gate();
}

TEST(HttpApi, ListFiltersByTagAndSearchesNamesTagsAndIds) {
  FakeRunner fake;
  fake.duration_ms = 1;
  TestDaemon t(fake.fn());
  json a = tiny_job(), b = tiny_job();
  a["name"] = "Loose Sand";
  a["tags"] = json::array({"sweep", "d50:5mm"});
  b["tags"] = json::array({"sweep"});
  const std::string ia = t.submit(a), ib = t.submit(b), ic = t.submit();
  auto ids = [&](const std::string& query) {
    auto r = t.cli->Get(("/api/v1/jobs?" + query).c_str());
    EXPECT_TRUE(r && r->status == 200) << query;
    std::vector<std::string> out;
    const json page = r && r->status == 200 ? json::parse(r->body) : json::object();
    if (page.contains("jobs"))
      for (const auto& j : page["jobs"]) out.push_back(j["id"]);
    return out;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(ids("tag=sweep"), (V{ib, ia}));
  EXPECT_EQ(ids("tag=d50%3A5mm"), (V{ia}));
  EXPECT_EQ(ids("q=loose%20sAND"), (V{ia}));          // the name, without case
  EXPECT_EQ(ids("q=50:5"), (V{ia}));                  // a tag
  EXPECT_EQ(ids("q=" + ic.substr(3, 10)), (V{ic}));    // the id
  EXPECT_EQ(ids("tag=sweep&q=loose"), (V{ia}));
  EXPECT_EQ(ids("tag=sweep&limit=1").size(), 1u);
  EXPECT_TRUE(ids("tag=none").empty());
  // the job and the list carry them; a job without has "" and []
  auto r = t.cli->Get(("/api/v1/jobs/" + ia).c_str());
  json ja = json::parse(r->body);
  EXPECT_EQ(ja["name"], "Loose Sand");
  EXPECT_EQ(ja["tags"], json::array({"sweep", "d50:5mm"}));
  json jc = json::parse(t.cli->Get(("/api/v1/jobs/" + ic).c_str())->body);
  EXPECT_EQ(jc["name"], "");
  EXPECT_EQ(jc["tags"], json::array());
  // (a bad tag's 422: tests/api/job_schema_test.cc and tests/python, against the real schema)
  EXPECT_EQ(t.cli->Get(("/api/v1/jobs?tag=" + std::string(41, 'x')).c_str())->status, 400);
}

TEST(HttpApi, QueueIsFifoWithinPriority) {
  FakeRunner fake;
  fake.duration_ms = 1;
  fake.close_gate();
  TestDaemon t(fake.fn());
  std::string blocker = t.submit();
  ASSERT_TRUE(fake.wait_started(1));
  auto with_prio = [](int p) {
    json j = tiny_job();
    j["priority"] = p;
    return j;
  };
  std::string a = t.submit(with_prio(0));
  std::string b = t.submit();
  std::string c = t.submit(with_prio(5));
  std::string d = t.submit(with_prio(5));
  std::string e = t.submit(with_prio(-1));
  EXPECT_EQ(t.get_job(c)["priority"], 5);
  fake.open_gate();
  t.wait_state(e, "succeeded");
  std::vector<std::string> expect{blocker, c, d, a, b, e};
  EXPECT_EQ(fake.started(), expect);
}

TEST(HttpApi, CancelQueuedAndRunningThenRetry) {
  FakeRunner fake;
  fake.duration_ms = 60000;
  TestDaemon t(fake.fn());
  std::string run = t.submit();
  std::string queued = t.submit();
  ASSERT_TRUE(fake.wait_started(1));
  t.wait_state(run, "running");
  auto c1 = t.cli->Delete(("/api/v1/jobs/" + queued).c_str());
  ASSERT_TRUE(c1);
  EXPECT_EQ(c1->status, 200);
  EXPECT_EQ(json::parse(c1->body)["state"], "cancelled");
  auto t0 = std::chrono::steady_clock::now();
  auto c2 = t.cli->Delete(("/api/v1/jobs/" + run).c_str());
  ASSERT_TRUE(c2);
  EXPECT_EQ(c2->status, 200);
  EXPECT_EQ(json::parse(c2->body)["state"], "cancelled");
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(1));
  // Terminal: cancelling again conflicts.
  expect_problem(t.cli->Delete(("/api/v1/jobs/" + run).c_str()), 409);
  expect_problem(t.cli->Delete("/api/v1/jobs/ffffffffffffffff"), 404);
  // Retry the cancelled one; it runs again.
  fake.duration_ms = 1;
  auto r = t.cli->Post(("/api/v1/jobs/" + queued + "/retry").c_str(), "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(json::parse(r->body)["attempts"], 2);
  json done = t.wait_state(queued, "succeeded");
  // Succeeded is terminal for retry too.
  expect_problem(t.cli->Post(("/api/v1/jobs/" + queued + "/retry").c_str(), "", "application/json"), 409);
}

TEST(HttpApi, FailedJobKeepsErrorAndCanBeRetried) {
  FakeRunner fake;
  fake.duration_ms = 1;
  fake.fail = true;
  TestDaemon t(fake.fn());
  std::string id = t.submit();
  json j = t.wait_state(id, "failed");
  EXPECT_NE(j["error"].get<std::string>().find("blew up"), std::string::npos);
  fake.fail = false;
  auto r = t.cli->Post(("/api/v1/jobs/" + id + "/retry").c_str(), "", "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  j = t.wait_state(id, "succeeded");
  EXPECT_TRUE(j["error"].is_null());
}

TEST(HttpApi, JobTimeoutFailsTheJob) {
  FakeRunner fake;
  fake.duration_ms = 60000;
  TestDaemon t(fake.fn(), [](server::DaemonOptions& o) { o.job_timeout_s = 0.3; });
  std::string id = t.submit();
  json j = t.wait_state(id, "failed", std::chrono::seconds(5));
  EXPECT_NE(j["error"].get<std::string>().find("0.3"), std::string::npos) << j.dump();
}

TEST(HttpApi, QueueFullIs503WithTheLimit) {
  FakeRunner fake;
  fake.close_gate();
  TestDaemon t(fake.fn(), [](server::DaemonOptions& o) { o.max_queue = 2; });
  t.submit();
  ASSERT_TRUE(fake.wait_started(1));
  t.submit();
  t.submit();
  auto res = t.cli->Post("/api/v1/jobs", tiny_job().dump(), "application/json");
  json p = expect_problem(res, 503);
  EXPECT_NE(p.value("detail", "").find("2"), std::string::npos);
  EXPECT_FALSE(res->get_header_value("Retry-After").empty());
  fake.open_gate();
}

TEST(HttpApi, TwoHundredConcurrentSubmissions) {
  FakeRunner fake;
  fake.duration_ms = 0;
  fake.frames = false;
  TestDaemon t(fake.fn(), [](server::DaemonOptions& o) { o.workers = 2; });
  std::mutex mu;
  std::set<std::string> ids;
  std::atomic<int> created{0};
  std::vector<std::thread> th;
  for (int k = 0; k < 8; ++k) {
    th.emplace_back([&] {
      auto c = t.client();
      for (int i = 0; i < 25; ++i) {
        auto r = c->Post("/api/v1/jobs", tiny_job().dump(), "application/json");
        if (r && r->status == 201) {
          ++created;
          std::lock_guard<std::mutex> l(mu);
          ids.insert(json::parse(r->body)["id"].get<std::string>());
        }
      }
    });
  }
  for (auto& x : th) x.join();
  EXPECT_EQ(created, 200);
  EXPECT_EQ(ids.size(), 200u);
  auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  size_t ok = 0;
  while (std::chrono::steady_clock::now() < end) {
    auto r = t.cli->Get("/api/v1/jobs?state=succeeded&limit=500");
    ok = json::parse(r->body)["jobs"].size();
    if (ok == 200) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(ok, 200u);
  auto all = json::parse(t.cli->Get("/api/v1/jobs?limit=500")->body)["jobs"];
  std::set<std::string> listed;
  for (const auto& j : all) listed.insert(j["id"].get<std::string>());
  EXPECT_EQ(listed, ids);
}

TEST(HttpApi, BearerTokenRequired) {
  FakeRunner fake;
  TestDaemon t(fake.fn(), [](server::DaemonOptions& o) { o.token = "s3cret-token"; });
  httplib::Client anon("127.0.0.1", t.d->port());
  auto r = anon.Get("/api/v1/health");
  json p = expect_problem(r, 401);
  EXPECT_FALSE(r->get_header_value("WWW-Authenticate").empty());
  anon.set_bearer_token_auth("wrong");
  expect_problem(anon.Get("/api/v1/jobs"), 401);
  expect_problem(anon.Post("/api/v1/jobs", tiny_job().dump(), "application/json"), 401);
  auto ok = t.cli->Get("/api/v1/health");  // t.cli carries the token
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200);
  t.submit();
  // Static files need no token.
  httplib::Client web("127.0.0.1", t.d->port());
  EXPECT_EQ(web.Get("/")->status, 200);
}

TEST(HttpApi, TokenFileAndNonLoopbackRules) {
  fs::path dir = make_temp_dir("tok");
  server::DaemonOptions o;
  o.port = 0;
  o.data_dir = (dir / "data").string();
  o.host = "0.0.0.0";
  {
    FakeRunner fake;
    server::Daemon d(o, fake.fn());
    std::string err;
    EXPECT_FALSE(d.start(&err));
    EXPECT_NE(err.find("token"), std::string::npos) << err;
  }
  std::ofstream(dir / "token") << "file-token\n";
  o.token_file = (dir / "token").string();
  o.host = "127.0.0.1";
  FakeRunner fake;
  server::Daemon d(o, fake.fn());
  std::string err;
  ASSERT_TRUE(d.start(&err)) << err;
  httplib::Client c("127.0.0.1", d.port());
  EXPECT_EQ(c.Get("/api/v1/health")->status, 401);
  c.set_bearer_token_auth("file-token");
  EXPECT_EQ(c.Get("/api/v1/health")->status, 200);
  d.stop();
  fs::remove_all(dir);
}

TEST(HttpApi, StaticFilesWithoutTraversal) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  auto idx = t.cli->Get("/");
  ASSERT_TRUE(idx);
  EXPECT_EQ(idx->status, 200);
  EXPECT_NE(idx->get_header_value("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(idx->body.find("<title>demd</title>"), std::string::npos);
  auto js = t.cli->Get("/js/app.js");
  ASSERT_TRUE(js);
  EXPECT_EQ(js->status, 200);
  EXPECT_NE(js->get_header_value("Content-Type").find("javascript"), std::string::npos);
  EXPECT_EQ(t.cli->Get("/missing.css")->status, 404);
  for (const char* p : {"/../secret.txt", "/js/../../secret.txt", "/%2e%2e/secret.txt", "/js/%2E%2E/%2e%2e/secret.txt"}) {
    auto r = t.cli->Get(p);
    ASSERT_TRUE(r) << p;
    EXPECT_TRUE(r->status == 400 || r->status == 404) << p << " -> " << r->status;
    EXPECT_EQ(r->body.find("top secret"), std::string::npos) << p;
  }
  // Straight through the handler too (no client-side normalisation).
  server::HttpRequest req;
  req.path = "/../secret.txt";
  EXPECT_EQ(t.d->api().handle(req).status, 400);
  req.path = "/js/../../secret.txt";
  EXPECT_EQ(t.d->api().handle(req).status, 400);
}

// --- Server-Sent Events --------------------------------------------------------------------------

namespace {
struct Collected {
  std::vector<server::SseParser::Message> msgs;
  bool ended = false;  // the server closed the stream
  int status = 0;
};
// Reads an event stream until the server ends it, or `stop` says so (then disconnects).
Collected collect(httplib::Client& c, const std::string& path, const std::string& last_id,
                  std::function<bool(const server::SseParser::Message&)> stop = nullptr) {
  Collected out;
  bool stopped = false;
  server::SseParser parser([&](const server::SseParser::Message& m) {
    out.msgs.push_back(m);
    if (stop && stop(m)) stopped = true;
  });
  httplib::Headers h;
  if (!last_id.empty()) h.emplace("Last-Event-ID", last_id);
  auto res = c.Get(path.c_str(), h,
                   [&](const httplib::Response& r) {
                     out.status = r.status;
                     EXPECT_EQ(r.get_header_value("Content-Type"), "text/event-stream");
                     return true;
                   },
                   [&](const char* d, size_t n) {
                     parser.feed(d, n);
                     return !stopped;
                   });
  out.ended = static_cast<bool>(res);
  return out;
}
}  // namespace

TEST(HttpApi, JobEventStreamReplaysAndEnds) {
  FakeRunner fake;
  fake.duration_ms = 150;
  TestDaemon t(fake.fn());
  std::string id = t.submit();
  auto c = t.client();
  Collected all = collect(*c, "/api/v1/jobs/" + id + "/events", "");
  ASSERT_TRUE(all.ended);
  ASSERT_GE(all.msgs.size(), 4u);
  long long prev = 0;
  std::set<std::string> types;
  for (const auto& m : all.msgs) {
    ASSERT_FALSE(m.id.empty());
    long long v = std::stoll(m.id);
    EXPECT_GT(v, prev);
    prev = v;
    types.insert(m.event);
    EXPECT_EQ(json::parse(m.data)["job_id"], id);
  }
  EXPECT_TRUE(types.count("state"));
  EXPECT_TRUE(types.count("progress"));
  EXPECT_TRUE(types.count("frame"));
  EXPECT_EQ(all.msgs.front().event, "state");
  EXPECT_EQ(json::parse(all.msgs.front().data)["state"], "queued");
  EXPECT_EQ(all.msgs.back().event, "state");
  EXPECT_EQ(json::parse(all.msgs.back().data)["state"], "succeeded");
  // Replay from the second event: exactly what followed it.
  Collected rest = collect(*c, "/api/v1/jobs/" + id + "/events", all.msgs[1].id);
  ASSERT_TRUE(rest.ended);
  ASSERT_EQ(rest.msgs.size(), all.msgs.size() - 2);
  EXPECT_EQ(rest.msgs.front().id, all.msgs[2].id);
  // Past the end: the final state (no id) and the end of the stream.
  Collected after = collect(*c, "/api/v1/jobs/" + id + "/events", all.msgs.back().id);
  ASSERT_TRUE(after.ended);
  ASSERT_EQ(after.msgs.size(), 1u);
  EXPECT_TRUE(after.msgs[0].id.empty());
  EXPECT_EQ(json::parse(after.msgs[0].data)["state"], "succeeded");
  expect_problem(c->Get("/api/v1/jobs/0000000000000000/events"), 404);
}

TEST(HttpApi, GlobalEventStreamAndDisconnect) {
  FakeRunner fake;
  fake.duration_ms = 50;
  TestDaemon t(fake.fn());
  std::string first = t.submit();
  t.wait_state(first, "succeeded");
  {
    // the store shows the final state just before its event is published: wait for the event
    // (replayed from the start), or the live stream below may still get it
    auto c = t.client();
    bool seen = false;
    collect(*c, "/api/v1/events", "0", [&](const server::SseParser::Message& m) {
      json d = json::parse(m.data);
      seen = m.event == "state" && d["state"] == "succeeded" && d["job_id"] == first;
      return seen;
    });
    ASSERT_TRUE(seen);
  }
  std::string first_last_id;
  {
    auto c = t.client();
    std::string id;
    std::thread sub([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      id = t.submit();
    });
    Collected got = collect(*c, "/api/v1/events", "", [&](const server::SseParser::Message& m) {
      json d = json::parse(m.data);
      return m.event == "state" && d["state"] == "succeeded";
    });
    sub.join();
    ASSERT_FALSE(got.msgs.empty());
    // Only live events (nothing of the first job) without Last-Event-ID.
    for (const auto& m : got.msgs) EXPECT_EQ(json::parse(m.data)["job_id"], id);
    first_last_id = got.msgs.front().id;
  }
  // The client went away: the stream ends on the daemon's side too.
  auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (t.d->api().open_streams() > 0 && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(t.d->api().open_streams(), 0);
  // Global replay from an id: the events after it, across jobs.
  auto c = t.client();
  Collected replay = collect(*c, "/api/v1/events", "0", [&](const server::SseParser::Message& m) {
    return m.id == first_last_id;
  });
  ASSERT_FALSE(replay.msgs.empty());
  EXPECT_EQ(json::parse(replay.msgs.front().data)["job_id"], first);
}

TEST(HttpApi, ShutdownIsNotBlockedByStreamsAndRequeuesRunningJobs) {
  FakeRunner fake;
  fake.duration_ms = 60000;
  fs::path dir = make_temp_dir("shutdown");
  std::string id;
  {
    TestDaemon t(fake.fn(), nullptr, dir);
    id = t.submit();
    ASSERT_TRUE(fake.wait_started(1));
    t.wait_state(id, "running");
    std::thread s1([&] {
      auto c = t.client();
      collect(*c, "/api/v1/jobs/" + id + "/events", "");
    });
    std::thread s2([&] {
      auto c = t.client();
      collect(*c, "/api/v1/events", "");
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    auto t0 = std::chrono::steady_clock::now();
    t.d->stop();
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
    s1.join();
    s2.join();
    t.dir.clear();  // keep the data for the restart below
    t.d.reset();
  }
  {
    server::JobStore store((dir / "data" / "demd.sqlite").string());
    auto r = store.get(id);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->state, server::JobState::kQueued);
    EXPECT_TRUE(r->resume);
  }
  FakeRunner again;
  again.duration_ms = 1;
  TestDaemon t2(again.fn(), nullptr, dir);
  json j = t2.wait_state(id, "succeeded");
  ASSERT_EQ(again.resumes().size(), 1u);
  EXPECT_TRUE(again.resumes()[0]);
  EXPECT_EQ(j["attempts"], 2);
  // the first attempt ran at least the 200 ms before the stop: elapsed counts it
  EXPECT_GE(j["elapsed_before_s"].get<double>(), 0.2);
}

TEST(HttpApi, RecoveryRequeuesJobsFoundRunning) {
  fs::path dir = make_temp_dir("recover");
  fs::create_directories(dir / "data");
  std::string running_id = server::random_job_id(), queued_id = server::random_job_id();
  {
    server::JobStore store((dir / "data" / "demd.sqlite").string());
    server::JobRecord r;
    r.id = running_id;
    r.seq = store.next_seq();
    r.state = server::JobState::kRunning;
    r.job = tiny_job();
    r.created_at = server::now_unix();
    // it had run 40 s (last heard of then) when the daemon stopped uncleanly
    r.started_at = r.created_at - 100;
    r.heard_at = r.started_at + 40;
    store.insert(r);
    r.started_at = r.heard_at = 0;
    r.id = queued_id;
    r.seq = store.next_seq();
    r.state = server::JobState::kQueued;
    store.insert(r);
  }
  FakeRunner fake;
  fake.duration_ms = 1;
  TestDaemon t(fake.fn(), nullptr, dir);
  json a = t.wait_state(running_id, "succeeded");
  json b = t.wait_state(queued_id, "succeeded");
  EXPECT_EQ(a["attempts"], 2);
  EXPECT_EQ(b["attempts"], 1);
  // elapsed counts over the attempts: the 40 s before the restart are kept
  EXPECT_NEAR(a["elapsed_before_s"].get<double>(), 40.0, 1e-6);
  EXPECT_EQ(b["elapsed_before_s"], 0.0);
  auto started = fake.started();
  ASSERT_EQ(started.size(), 2u);
  EXPECT_EQ(started[0], running_id);
  EXPECT_TRUE(fake.resumes()[0]);
  EXPECT_FALSE(fake.resumes()[1]);
}

// The real engine, end to end (the generic small scene).
TEST(EndToEnd, RealRunJobSmallScene) {
  TestDaemon t(nullptr);  // one engine thread: OpenMP spinning on a busy 2-core machine is slow
  std::string id = t.submit(tiny_job());
  json j = t.wait_state(id, "terminal", std::chrono::seconds(60));
  ASSERT_EQ(j["state"], "succeeded") << j.dump();
  auto series = t.cli->Get(("/api/v1/jobs/" + id + "/series").c_str());
  ASSERT_TRUE(series);
  EXPECT_EQ(series->status, 200);
  auto h5 = t.cli->Get(("/api/v1/jobs/" + id + "/result").c_str());
  ASSERT_TRUE(h5);
  EXPECT_EQ(h5->status, 200);
  EXPECT_GT(h5->body.size(), 0u);
}

// The second job of the same settling starts from the first one's settled packing (DATA/settled);
// the API says so while it runs (latest) and in its summary, naming the first job.
TEST(EndToEnd, ASecondJobOfTheSameSettlingReusesThePacking) {
  TestDaemon t(nullptr);
  auto job = [](double v) {
    return json{{"scene", "earth_pressure"},
                {"params", {{"d50", 0.01}, {"count", 150}, {"length", 0.15}, {"height", 0.1},
                            {"wall_velocity", v}, {"u_over_h_end", 0.005}, {"settle_max_time", 1.0}}},
                {"output", {{"frames_at", json::array()}, {"frame_every", 0.0}}}};
  };
  const std::string a = t.submit(job(0.2));
  json ja = t.wait_state(a, "terminal", std::chrono::seconds(60));
  ASSERT_EQ(ja["state"], "succeeded") << ja.dump();
  EXPECT_EQ(ja["summary"]["settled_packing"]["stored"], true);
  const std::string b = t.submit(job(0.1));
  json jb = t.wait_state(b, "terminal", std::chrono::seconds(60));
  ASSERT_EQ(jb["state"], "succeeded") << jb.dump();
  EXPECT_EQ(jb["summary"]["settled_packing"]["reused"], true);
  EXPECT_EQ(jb["summary"]["settled_packing"]["from_job"], a);
  EXPECT_EQ(jb["latest"]["settled_packing"]["from_job"], a);
  EXPECT_TRUE(fs::exists(fs::path(t.opt.data_dir) / "settled" /
                         (jb["summary"]["settled_packing"]["key"].get<std::string>() + ".ckpt")));
}

// An element test through the daemon: the triaxial scene's job runs to its summary's
// element_test block, and its series carry the scene's columns.
TEST(EndToEnd, TriaxialJobRunsToItsElementTestSummary) {
  TestDaemon t(nullptr);
  const json job = {{"scene", "triaxial"},
                    {"params", {{"count", 150}, {"axial_strain_end", 0.02}}},
                    {"output", {{"frames_at", json::array()}, {"frame_every", 0.0}}}};
  const std::string id = t.submit(job);
  json j = t.wait_state(id, "terminal", std::chrono::seconds(60));
  ASSERT_EQ(j["state"], "succeeded") << j.dump();
  const json& b = j["summary"]["element_test"];
  EXPECT_GT(b["phi_peak_deg"].get<double>(), 0);
  EXPECT_GT(b["e0"].get<double>(), 0);
  auto series = t.cli->Get(("/api/v1/jobs/" + id + "/series").c_str());
  ASSERT_TRUE(series);
  EXPECT_EQ(series->status, 200);
  EXPECT_NE(series->body.find("\"stress_ratio\""), std::string::npos);
  // a bad element job is refused at its field
  auto bad = t.cli->Post("/api/v1/jobs", R"({"scene":"biaxial","params":{"sigma_3":0}})", "application/json");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 422);
  EXPECT_NE(bad->body.find("/params/sigma_3"), std::string::npos) << bad->body;
}
