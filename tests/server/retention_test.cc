// Retention and deleting a job's files: an ended job's folder can be removed on request (the
// record and summary stay, the files answer 410), and --keep-jobs / --keep-days remove ended jobs
// whole; running and queued jobs are never touched. Health and metrics give the disk use.
#include <chrono>
#include <thread>

#include "tests/server/test_daemon.h"

using namespace testing_server;
using nlohmann::json;

TEST(Retention, DeleteFilesOfAnEndedJob) {
  FakeRunner fake;
  TestDaemon t(fake.fn());
  const std::string id = t.submit();
  ASSERT_EQ(t.wait_state(id, "terminal")["state"], "succeeded");
  const fs::path dir = fs::path(t.opt.data_dir) / "jobs" / id;
  ASSERT_TRUE(fs::exists(dir / "result.h5"));
  auto del = t.cli->Delete(("/api/v1/jobs/" + id + "/files").c_str());
  ASSERT_TRUE(del);
  ASSERT_EQ(del->status, 200) << del->body;
  EXPECT_TRUE(json::parse(del->body)["files_deleted"].get<bool>());
  EXPECT_FALSE(fs::exists(dir));
  json j = t.get_job(id);
  EXPECT_EQ(j["state"], "succeeded");
  EXPECT_TRUE(j["files_deleted"].get<bool>());
  expect_problem(t.cli->Get(("/api/v1/jobs/" + id + "/result").c_str()), 410);
  expect_problem(t.cli->Get(("/api/v1/jobs/" + id + "/series").c_str()), 410);
  // a running job's files stay
  fake.close_gate();
  const std::string running = t.submit();
  t.wait_state(running, "running");
  expect_problem(t.cli->Delete(("/api/v1/jobs/" + running + "/files").c_str()), 409);
  fake.open_gate();
  t.wait_state(running, "terminal");
  expect_problem(t.cli->Delete("/api/v1/jobs/nosuchjob/files"), 404);
}

TEST(Retention, KeepJobsRemovesTheOldestEndedJobsWhole) {
  FakeRunner fake;
  TestDaemon t(fake.fn(), [](server::DaemonOptions& o) {
    o.keep_jobs = 2;
    o.storage_check_ms = 50;
    o.prune_interval_ms = 50;
    o.data_size_interval_ms = 50;
  });
  std::vector<std::string> ids;
  for (int i = 0; i < 4; ++i) {
    ids.push_back(t.submit());
    t.wait_state(ids.back(), "terminal");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));  // distinct end times
  }
  fake.close_gate();
  const std::string running = t.submit();
  t.wait_state(running, "running");
  auto gone = [&](const std::string& id) {
    auto r = t.cli->Get(("/api/v1/jobs/" + id).c_str());
    return r && r->status == 404;
  };
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!(gone(ids[0]) && gone(ids[1])) && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(gone(ids[0]));
  EXPECT_TRUE(gone(ids[1]));
  EXPECT_FALSE(gone(ids[2]));
  EXPECT_FALSE(gone(ids[3]));
  EXPECT_FALSE(gone(running));
  EXPECT_FALSE(fs::exists(fs::path(t.opt.data_dir) / "jobs" / ids[0]));
  EXPECT_TRUE(fs::exists(fs::path(t.opt.data_dir) / "jobs" / ids[3] / "result.h5"));
  // the disk use is reported
  json h = json::parse(t.cli->Get("/api/v1/health")->body);
  EXPECT_GT(h["storage"]["data_bytes"].get<double>(), 0) << h.dump();
  EXPECT_GT(h["storage"]["free_bytes"].get<double>(), 0) << h.dump();
  const std::string m = t.cli->Get("/api/v1/metrics")->body;
  EXPECT_NE(m.find("demd_data_bytes "), std::string::npos);
  EXPECT_NE(m.find("demd_disk_free_bytes "), std::string::npos);
  fake.open_gate();
  t.wait_state(running, "terminal");
}

TEST(Retention, KeepDaysParsesAndRemovesNothingRecent) {
  server::DaemonOptions o;
  const char* argv[] = {"demd", "--keep-days", "0.5", "--keep-jobs", "10"};
  EXPECT_EQ(server::parse_daemon_args(5, const_cast<char**>(argv), &o), "");
  EXPECT_DOUBLE_EQ(o.keep_days, 0.5);
  EXPECT_EQ(o.keep_jobs, 10);
  const char* bad[] = {"demd", "--keep-days", "-1"};
  EXPECT_NE(server::parse_daemon_args(3, const_cast<char**>(bad), &o), "");
  FakeRunner fake;
  TestDaemon t(fake.fn(), [](server::DaemonOptions& x) {
    x.keep_days = 1;
    x.storage_check_ms = 50;
    x.prune_interval_ms = 50;
  });
  const std::string id = t.submit();
  t.wait_state(id, "terminal");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(t.get_job(id)["state"], "succeeded");  // ended a moment ago: kept
}
