// The studies' routes end to end through an in-process daemon (server/http_api_studies.cc):
// submit, progress, the table and aggregates, cancel, retry, a restart, the CSV and HDF5
// exports, and a study refused whole. A synthetic runner gives each member a K curve of known
// mean and spread over its replicas; a last test runs tiny real earth_pressure members.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "server/study_aggregate.h"
#include "tests/server/test_daemon.h"

using namespace testing_server;
using nlohmann::json;

namespace {

// K_max = 1 + 10 v + seed; K(u/h) = K_max (u/h) / 0.02 over u/h 0..0.02 after settling rows at
// u/h = 0. With seeds 1..3 a group's K_max has mean 3 + 10 v and standard deviation 1. A closed
// gate holds every member running (until cancelled); fail_seed fails that seed's members once.
class SyntheticRunner {
 public:
  std::atomic<bool> gate{true};
  std::atomic<int> fail_seed{-1};
  std::atomic<int> runs{0};

  server::RunFn fn() {
    return [this](const json& job, const api::RunOptions& o, const api::RunCallbacks& cb) {
      return run(job, o, cb);
    };
  }

 private:
  api::RunResult run(const json& job, const api::RunOptions& o, const api::RunCallbacks& cb) {
    ++runs;
    while (!gate) {
      if (o.cancel && o.cancel->load()) return {api::RunResult::Status::kCancelled, "", nullptr};
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    const double v = job["params"]["wall_velocity"];
    const int seed = job["params"]["seed"];
    const double kmax = 1 + 10 * v + seed;
    json rows = json::array();
    for (int i = 0; i < 3; ++i) rows.push_back({0.0, 0.5});
    for (int i = 0; i <= 20; ++i) rows.push_back({0.001 * i, kmax * 0.001 * i / 0.02});
    fs::create_directories(o.out_dir);
    std::ofstream(fs::path(o.out_dir) / "series.json")
        << json{{"columns", {"u_over_h", "K"}}, {"units", {"-", "-"}}, {"rows", rows}}.dump();
    if (cb.on_progress) cb.on_progress({{"phase", "push"}, {"progress", 1.0}, {"u_over_h", 0.02}});
    if (int want = seed; fail_seed.compare_exchange_strong(want, -1))
      return {api::RunResult::Status::kFailed, "the packing blew up: lower the time step", nullptr};
    return {api::RunResult::Status::kSucceeded, "",
            json{{"K_max", kmax}, {"e0", 0.3}, {"resumed", false},
                 {"loading", {{"push_time_s", 1.0}, {"mode", "constant"}}}}};
  }
};

json tiny_base() {
  return {{"scene", "earth_pressure"},
          {"params", {{"d50", 0.01}, {"count", 150}, {"length", 0.15}, {"height", 0.1},
                      {"wall_velocity", 0.2}, {"u_over_h_end", 0.01}, {"settle_max_time", 1.0}}},
          {"output", {{"frames_at", json::array()}, {"frame_every", 0.0}}}};
}

json speeds_study() {
  return {{"name", "speeds"},
          {"base", tiny_base()},
          {"grid", {{"/params/wall_velocity", {0.1, 0.2}}}},
          {"replicas", 3}};
}

httplib::Result post(TestDaemon& t, const std::string& path, const json& body) {
  return t.cli->Post(path, body.dump(), "application/json");
}

json get(TestDaemon& t, const std::string& path) {
  auto res = t.cli->Get(path);
  EXPECT_TRUE(res);
  if (!res) return nullptr;
  EXPECT_EQ(res->status, 200) << path << ": " << res->body;
  return json::parse(res->body, nullptr, false);
}

json wait_study(TestDaemon& t, const std::string& id, const std::vector<std::string>& states,
                std::chrono::seconds timeout = std::chrono::seconds(30)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  json s;
  while (std::chrono::steady_clock::now() < end) {
    s = get(t, "/api/v1/studies/" + id + "?table=false");
    if (s.is_object() && std::find(states.begin(), states.end(), s.value("state", "")) != states.end())
      return s;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ADD_FAILURE() << "study " << id << " never reached " << json(states).dump() << ": " << s.dump();
  return s;
}

size_t column(const json& table, const std::string& name) {
  for (size_t c = 0; c < table["columns"].size(); ++c) {
    if (table["columns"][c]["name"] == name) return c;
  }
  ADD_FAILURE() << "no column " << name;
  return 0;
}

std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string cell;
  bool quoted = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') cell += '"', ++i;
      else if (c == '"') quoted = false;
      else cell += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(cell);
      cell.clear();
    } else if (c == '\r') {
    } else if (c == '\n') {
      rows.back().push_back(cell);
      cell.clear();
      rows.emplace_back();
    } else {
      cell += c;
    }
  }
  rows.pop_back();  // after the last line break
  return rows;
}

}  // namespace

TEST(StudiesApi, SubmitAggregateRetryRestartExport) {
  SyntheticRunner run;
  run.fail_seed = 3;  // the first member of seed 3 to run fails once
  auto t = std::make_unique<TestDaemon>(run.fn(), [](server::DaemonOptions& o) { o.workers = 1; });
  auto res = post(*t, "/api/v1/studies", speeds_study());
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 201) << res->body;
  const json created = json::parse(res->body);
  const std::string id = created["id"];
  EXPECT_EQ(res->get_header_value("Location"), "/api/v1/studies/" + id);
  EXPECT_EQ(created["name"], "speeds");
  EXPECT_EQ(created["counts"]["total"], 6);
  EXPECT_EQ(created["varied"], json({"/params/wall_velocity", "/params/seed"}));
  EXPECT_EQ(created["replica_pointer"], "/params/seed");
  ASSERT_EQ(created["members"].size(), 6u);
  EXPECT_EQ(created["members"][4]["varied"], json({{"/params/wall_velocity", 0.2}, {"/params/seed", 2}}));
  const std::string member4 = created["members"][4]["job_id"];
  const json job4 = t->get_job(member4);
  EXPECT_EQ(job4["study_id"], id);
  EXPECT_EQ(job4["job"]["params"]["seed"], 2);
  EXPECT_EQ(job4["job"]["params"]["wall_velocity"], 0.2);

  json s = wait_study(*t, id, {"succeeded", "failed"});
  EXPECT_EQ(s["state"], "failed");
  EXPECT_EQ(s["counts"]["succeeded"], 5);
  EXPECT_EQ(s["counts"]["failed"], 1);
  // the members' state changes made study events with the counts
  bool study_event = false;
  for (const auto& e : t->d->bus().since(0)) {
    if (e.type == "study" && e.data["study_id"] == id && e.data["counts"]["failed"] == 1) study_event = true;
  }
  EXPECT_TRUE(study_event);

  s = get(*t, "/api/v1/studies/" + id);
  const json& table = s["table"];
  ASSERT_EQ(table["rows"].size(), 6u);
  const size_t cv = column(table, "/params/wall_velocity"), ck = column(table, "K_max");
  EXPECT_EQ(table["columns"][cv]["unit"], "m/s");  // from the job schema
  EXPECT_EQ(table["columns"][ck]["unit"], "-");
  column(table, "loading.push_time_s");
  EXPECT_EQ(table["rows"][4][ck], 1 + 10 * 0.2 + 2);
  EXPECT_TRUE(table["rows"][2][ck].is_null());  // the failed member (seed 3 of 0.1)
  EXPECT_EQ(table["rows"][2][column(table, "state")], "failed");
  const json& groups = s["aggregates"]["groups"];
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0]["succeeded"], 2);
  EXPECT_EQ(groups[1]["values"]["K_max"]["n"], 3);

  // retry requeues the failed member only; then every group has its three replicas
  res = t->cli->Post("/api/v1/studies/" + id + "/retry", "", "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(res->body)["changed"], 1);
  wait_study(*t, id, {"succeeded"});
  res = t->cli->Post("/api/v1/studies/" + id + "/retry", "", "application/json");
  expect_problem(res, 409);
  s = get(*t, "/api/v1/studies/" + id + "?points=5");
  for (int g = 0; g < 2; ++g) {
    const double v = 0.1 * (g + 1), mean = 3 + 10 * v;
    const json& gr = s["aggregates"]["groups"][g];
    EXPECT_EQ(gr["varied"], json({{"/params/wall_velocity", v}}));
    const json& k = gr["values"]["K_max"];
    EXPECT_EQ(k["n"], 3);
    EXPECT_NEAR(k["mean"].get<double>(), mean, 1e-12);
    EXPECT_NEAR(k["sd"].get<double>(), 1.0, 1e-12);
    const double half = server::study::t975(2) / std::sqrt(3.0);
    EXPECT_NEAR(k["ci95_lo"].get<double>(), mean - half, 1e-12);
    EXPECT_NEAR(k["ci95_hi"].get<double>(), mean + half, 1e-12);
    EXPECT_EQ(gr["values"]["e0"]["sd"], 0.0);
    // the K curve on 5 points over u/h 0..0.02 (the settling rows collapse to the first)
    const json& c = gr["K_curve"];
    ASSERT_TRUE(c.is_object()) << gr.dump();
    ASSERT_EQ(c["u_over_h"].size(), 5u);
    EXPECT_DOUBLE_EQ(c["u_over_h"][4].get<double>(), 0.02);
    EXPECT_NEAR(c["mean"][2].get<double>(), mean * 0.5, 1e-9);
    EXPECT_NEAR(c["sd"][4].get<double>(), 1.0, 1e-9);
    EXPECT_NEAR(c["ci95_hi"][4].get<double>(), mean + half, 1e-9);
  }
  expect_problem(t->cli->Get("/api/v1/studies/" + id + "?points=1"), 400);

  // CSV: a header with units, one row per member
  res = t->cli->Get("/api/v1/studies/" + id + "/table.csv");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Type"), "text/csv; charset=utf-8");
  const auto csv = parse_csv(res->body);
  ASSERT_EQ(csv.size(), 7u) << res->body;
  EXPECT_EQ(csv[0][cv], "/params/wall_velocity [m/s]");
  EXPECT_EQ(csv[0][ck], "K_max [-]");
  for (size_t r = 1; r < csv.size(); ++r) {
    ASSERT_EQ(csv[r].size(), csv[0].size());
    EXPECT_DOUBLE_EQ(std::stod(csv[r][ck]), s["table"]["rows"][r - 1][ck].get<double>());
  }
  res = t->cli->Get("/api/v1/studies/" + id + "/table.h5");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200);
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/x-hdf5");
  EXPECT_EQ(res->body.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));

  // a restart on the same data folder finds the study, its members and their summaries
  const json before = get(*t, "/api/v1/studies/" + id);
  t->d->stop();
  t->d = std::make_unique<server::Daemon>(t->opt, run.fn());
  std::string err;
  ASSERT_TRUE(t->d->start(&err)) << err;
  t->cli = t->client();
  const json after = get(*t, "/api/v1/studies/" + id);
  EXPECT_EQ(after["table"], before["table"]);
  EXPECT_EQ(after["aggregates"], before["aggregates"]);
  const json list = get(*t, "/api/v1/studies");
  ASSERT_EQ(list["studies"].size(), 1u);
  EXPECT_EQ(list["studies"][0]["id"], id);
  EXPECT_EQ(list["studies"][0]["state"], "succeeded");
  EXPECT_FALSE(list["studies"][0].contains("table"));
  expect_problem(t->cli->Get("/api/v1/studies/0123456789abcdef"), 404);
}

TEST(StudiesApi, CancelEveryMemberThenRetryThem) {
  SyntheticRunner run;
  run.gate = false;  // members run until cancelled
  TestDaemon t(run.fn(), [](server::DaemonOptions& o) {
    o.workers = 2;
    o.max_queue = 4;
  });
  json body = speeds_study();
  body["replicas"] = 2;
  const json created = json::parse(post(t, "/api/v1/studies", body)->body);
  const std::string id = created["id"];
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (run.runs < 2 && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  json s = get(t, "/api/v1/studies/" + id + "?table=false");
  EXPECT_EQ(s["state"], "running");
  EXPECT_EQ(s["counts"]["running"], 2);
  EXPECT_EQ(s["counts"]["queued"], 2);
  // a second study of 4 does not fit a queue of 4 with 2 waiting: refused whole
  expect_problem(post(t, "/api/v1/studies", body), 503);
  EXPECT_EQ(get(t, "/api/v1/studies")["studies"].size(), 1u);

  auto res = t.cli->Delete("/api/v1/studies/" + id);
  ASSERT_TRUE(res);
  ASSERT_TRUE(res->status == 200 || res->status == 202) << res->body;
  EXPECT_EQ(json::parse(res->body)["changed"], 4);
  s = wait_study(t, id, {"cancelled"});
  EXPECT_EQ(s["counts"]["cancelled"], 4);
  expect_problem(t.cli->Delete("/api/v1/studies/" + id), 409);

  run.gate = true;
  res = t.cli->Post("/api/v1/studies/" + id + "/retry", "", "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(res->body)["changed"], 4);
  s = wait_study(t, id, {"succeeded"});
  EXPECT_EQ(s["counts"]["succeeded"], 4);
}

// A study with bad members is refused whole: every problem named by member, its values and
// the pointer, and nothing queued.
TEST(StudiesApi, InvalidStudyNamesEveryProblemAndQueuesNothing) {
  SyntheticRunner run;
  TestDaemon t(run.fn(), [](server::DaemonOptions& o) { o.max_study_members = 10; });
  json body = {{"base", tiny_base()},
               {"grid", {{"/params/wall_velocity", {0.1, -5.0}}, {"/params/d50", {0.01, -1.0}}}}};
  auto res = post(t, "/api/v1/studies", body);
  json p = expect_problem(res, 422);
  EXPECT_EQ(p["type"], "urn:demd:problem:invalid-study");
  // members: (d50, v) = (0.01, 0.1), (0.01, -5), (-1, 0.1), (-1, -5): 1 + 1 + 2 problems
  EXPECT_NE(p["detail"].get<std::string>().find("in 3 of its 4 members"), std::string::npos) << p.dump();
  std::set<std::string> named;
  for (const auto& e : p["errors"]) named.insert(e["where"].get<std::string>() + " " + e["pointer"].get<std::string>());
  EXPECT_EQ(named, (std::set<std::string>{
                       "members[1] (/params/d50=0.01, /params/wall_velocity=-5.0) /params/wall_velocity",
                       "members[2] (/params/d50=-1.0, /params/wall_velocity=0.1) /params/d50",
                       "members[3] (/params/d50=-1.0, /params/wall_velocity=-5.0) /params/d50",
                       "members[3] (/params/d50=-1.0, /params/wall_velocity=-5.0) /params/wall_velocity"}))
      << p.dump(1);
  EXPECT_EQ(p["errors"][0]["member"], 1);
  EXPECT_EQ(p["errors"][0]["varied"], json({{"/params/d50", 0.01}, {"/params/wall_velocity", -5.0}}));
  // a structural problem is named by its pointer into the body
  p = expect_problem(post(t, "/api/v1/studies", {{"base", tiny_base()}, {"grid", {{"/params/d50", 0.01}}}}), 422);
  EXPECT_EQ(p["errors"][0]["pointer"], "/grid/~1params~1d50");
  // over --max-study-members
  p = expect_problem(post(t, "/api/v1/studies", {{"base", tiny_base()}, {"replicas", 11}}), 422);
  EXPECT_EQ(p["type"], "urn:demd:problem:study-too-large");
  EXPECT_NE(p["detail"].get<std::string>().find("11 members"), std::string::npos);
  EXPECT_NE(p["detail"].get<std::string>().find("at most 10"), std::string::npos);
  expect_problem(t.cli->Post("/api/v1/studies", "{", "application/json"), 400);
  expect_problem(t.cli->Post("/api/v1/studies", "{}", "text/plain"), 415);
  EXPECT_EQ(get(t, "/api/v1/jobs")["jobs"].size(), 0u);
  EXPECT_EQ(get(t, "/api/v1/studies")["studies"].size(), 0u);
  EXPECT_EQ(run.runs, 0);
}

// Tiny real earth_pressure members (api::run_job): two seeds, their summaries in the table
// and the K curve aggregated from their series.
TEST(StudiesApi, RealEarthPressureReplicas) {
  TestDaemon t(nullptr, [](server::DaemonOptions& o) { o.workers = 2; });
  json body = {{"base", tiny_base()}, {"replicas", 2}};
  auto res = post(t, "/api/v1/studies", body);
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 201) << res->body;
  const std::string id = json::parse(res->body)["id"];
  json s = wait_study(t, id, {"succeeded", "failed", "cancelled"}, std::chrono::seconds(120));
  ASSERT_EQ(s["state"], "succeeded") << s.dump(1);
  s = get(t, "/api/v1/studies/" + id);
  const json& table = s["table"];
  const size_t ck = column(table, "K_max"), ce = column(table, "e0");
  for (const auto& row : table["rows"]) {
    EXPECT_GT(row[ck].get<double>(), 0.0);
    EXPECT_GT(row[ce].get<double>(), 0.0);
  }
  // two seeds, two packings: K_max differs, so the spread is positive
  const json& g = s["aggregates"]["groups"][0];
  EXPECT_EQ(g["succeeded"], 2);
  EXPECT_GT(g["values"]["K_max"]["sd"].get<double>(), 0.0);
  const json& c = g["K_curve"];
  ASSERT_TRUE(c.is_object()) << g.dump();
  EXPECT_EQ(c["n"], 2);
  EXPECT_EQ(c["u_over_h"].size(), 101u);
  EXPECT_GT(c["u_over_h"].back().get<double>(), 0.005);
}

TEST(StudiesApi, MaxStudyMembersOption) {
  const char* argv[] = {"demd", "--max-study-members", "12"};
  server::DaemonOptions o;
  EXPECT_EQ(o.max_study_members, 1000u);
  EXPECT_EQ(server::parse_daemon_args(3, const_cast<char**>(argv), &o), "");
  EXPECT_EQ(o.max_study_members, 12u);
  const char* zero[] = {"demd", "--max-study-members", "0"};
  EXPECT_NE(server::parse_daemon_args(3, const_cast<char**>(zero), &o), "");
  EXPECT_NE(server::daemon_usage().find("--max-study-members"), std::string::npos);
}
