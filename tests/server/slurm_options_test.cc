// The parts of the Slurm executor that need no Slurm: the per-job slurm block's checks, demd's
// --executor and --slurm-* arguments, the 422 of a slurm block on a local daemon (in a job or a study), the executor
// field of a record (stored, served, cleared by a retry) and the queue's re-attach order (jobs
// held by Slurm go first at start, whatever their priority). The executor against a real Slurm
// is tests/slurm/slurm_executor_test.py.
#include <gtest/gtest.h>

#include <set>

#include "server/slurm_executor.h"
#include "tests/server/test_daemon.h"

namespace {

using nlohmann::json;
using testing_server::FakeRunner;
using testing_server::make_temp_dir;
namespace fs = std::filesystem;

std::set<std::string> pointers(const std::vector<api::FieldError>& errs) {
  std::set<std::string> p;
  for (const auto& e : errs) p.insert(e.pointer);
  return p;
}

TEST(SlurmOptions, BlockNamesEachBadField) {
  EXPECT_TRUE(server::check_slurm_block(json::object()).empty());
  EXPECT_TRUE(server::check_slurm_block({{"partition", "gpu-a100"}, {"time_limit_s", 3600}, {"cpus", 8}})
                  .empty());
  EXPECT_EQ(pointers(server::check_slurm_block({{"partition", "a b"},
                                                {"time_limit_s", 0},
                                                {"cpus", 1025},
                                                {"queue", "x"}})),
            (std::set<std::string>{"/slurm/partition", "/slurm/time_limit_s", "/slurm/cpus",
                                   "/slurm/queue"}));
  EXPECT_EQ(pointers(server::check_slurm_block({{"time_limit_s", 1.5}, {"cpus", "2"}})),
            (std::set<std::string>{"/slurm/time_limit_s", "/slurm/cpus"}));
  EXPECT_EQ(pointers(server::check_slurm_block(json::array())), (std::set<std::string>{"/slurm"}));
  // a partition name is never a shell word or a second option
  EXPECT_FALSE(server::check_slurm_block({{"partition", "x;rm"}}).empty());
  EXPECT_FALSE(server::check_slurm_block({{"partition", std::string(65, 'a')}}).empty());
}

std::string parse(std::vector<std::string> args, server::DaemonOptions* o) {
  std::vector<char*> argv{const_cast<char*>("demd")};
  for (auto& a : args) argv.push_back(a.data());
  return server::parse_daemon_args(static_cast<int>(argv.size()), argv.data(), o);
}

TEST(SlurmOptions, DaemonArguments) {
  server::DaemonOptions o;
  EXPECT_EQ(o.executor, "local");
  ASSERT_EQ(parse({"--executor", "slurm", "--slurm-partition", "compute", "--slurm-account=lab",
                   "--slurm-time", "7200", "--slurm-cpus", "4", "--slurm-max-jobs", "50",
                   "--slurm-bin-dir", "/opt/slurm/bin", "--dem-bin", "/shared/dem"},
                  &o),
            "");
  EXPECT_EQ(o.executor, "slurm");
  EXPECT_EQ(o.slurm.partition, "compute");
  EXPECT_EQ(o.slurm.account, "lab");
  EXPECT_EQ(o.slurm.time_limit_s, 7200);
  EXPECT_EQ(o.slurm.cpus, 4);
  EXPECT_EQ(o.slurm.max_jobs, 50);
  EXPECT_EQ(o.slurm.bin_dir, "/opt/slurm/bin");
  EXPECT_EQ(o.slurm.dem_bin, "/shared/dem");
  for (const auto& bad : std::vector<std::vector<std::string>>{{"--executor", "pbs"},
                                                              {"--slurm-partition", "a b"},
                                                              {"--slurm-account", "-x"},
                                                              {"--slurm-time", "-1"},
                                                              {"--slurm-cpus", "0"},
                                                              {"--slurm-max-jobs", "two"}}) {
    server::DaemonOptions p;
    EXPECT_NE(parse(bad, &p), "") << bad[0] << " " << bad[1];
  }
}

TEST(SlurmOptions, SlurmBlockOnALocalDaemonGets422) {
  FakeRunner fake;
  testing_server::TestDaemon t(fake.fn());
  json job = testing_server::tiny_job();
  job["slurm"] = {{"cpus", 2}};
  auto r = t.cli->Post("/api/v1/jobs", job.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422);
  const json p = json::parse(r->body);
  ASSERT_EQ(p["errors"].size(), 1u);
  EXPECT_EQ(p["errors"][0]["pointer"], "/slurm");
  EXPECT_NE(p["errors"][0]["message"].get<std::string>().find("--executor slurm"), std::string::npos);
}

// A study's members are checked as jobs are: a slurm block in the base on a local daemon is a
// problem of every member, and nothing is queued.
TEST(SlurmOptions, StudyWithSlurmBlockOnALocalDaemonGets422) {
  FakeRunner fake;
  testing_server::TestDaemon t(fake.fn());
  json base = testing_server::tiny_job();
  base["slurm"] = {{"cpus", 2}};
  const json study = {{"base", base}, {"replicas", 2}};
  auto r = t.cli->Post("/api/v1/studies", study.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422);
  const json p = json::parse(r->body);
  EXPECT_EQ(p["type"], "urn:demd:problem:invalid-study");
  ASSERT_EQ(p["errors"].size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(p["errors"][k]["member"], k);
    EXPECT_EQ(p["errors"][k]["pointer"], "/slurm");
    EXPECT_NE(p["errors"][k]["message"].get<std::string>().find("--executor slurm"),
              std::string::npos);
  }
  auto jobs = t.cli->Get("/api/v1/jobs");
  ASSERT_TRUE(jobs);
  EXPECT_TRUE(json::parse(jobs->body)["jobs"].empty());
}

// The executor field survives the store's round trip and the API shows it; a retry clears it
// (the retried job is a new Slurm job, not the old one re-attached).
TEST(SlurmOptions, ExecutorFieldIsStoredServedAndClearedByRetry) {
  const auto dir = make_temp_dir("slurm-store");
  const json ex = {{"kind", "slurm"}, {"slurm_job_id", 42}, {"cpus", 2}};
  {
    server::JobStore store((dir / "demd.sqlite").string());
    server::JobRecord r;
    r.id = "00000000000000aa";
    r.seq = store.next_seq();
    r.state = server::JobState::kFailed;
    r.job = testing_server::tiny_job();
    r.executor = ex;
    store.insert(r);
  }
  server::JobStore store((dir / "demd.sqlite").string());
  auto r = store.get("00000000000000aa");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->executor, ex);
  EXPECT_EQ(r->to_api_json()["executor"], ex);
  EXPECT_FALSE(server::SlurmExecutor::holds_slurm_job(*r));  // it has ended
  server::EventBus bus(100, 0);
  server::QueueConfig qc;
  qc.data_dir = dir.string();
  FakeRunner fake;
  server::JobQueue q(qc, store, bus, fake.fn());
  ASSERT_EQ(q.retry(r->id).status, server::JobQueue::Status::kOk);
  EXPECT_TRUE(store.get(r->id)->executor.is_null());
  fs::remove_all(dir);
}

// At start, jobs whose Slurm job may still run wait ahead of a higher-priority job that was
// never submitted: a worker re-attaches to each before anything new goes to Slurm.
TEST(SlurmOptions, HeldJobsGoFirstAtStart) {
  const auto dir = make_temp_dir("slurm-first");
  server::JobStore store((dir / "demd.sqlite").string());
  auto add = [&](const std::string& id, server::JobState st, int priority, json ex) {
    server::JobRecord r;
    r.id = id;
    r.seq = store.next_seq();
    r.state = st;
    r.priority = priority;
    r.job = testing_server::tiny_job();
    r.executor = std::move(ex);
    store.insert(r);
  };
  add("000000000000000a", server::JobState::kQueued, 100, nullptr);  // never submitted
  add("000000000000000b", server::JobState::kRunning, 0, {{"kind", "slurm"}, {"slurm_job_id", 7}});
  add("000000000000000c", server::JobState::kQueued, -5, {{"kind", "slurm"}, {"slurm_job_id", 8}});
  server::EventBus bus(100, 0);
  server::QueueConfig qc;
  qc.data_dir = dir.string();
  qc.workers = 1;
  qc.goes_first = &server::SlurmExecutor::holds_slurm_job;
  FakeRunner fake;
  fake.duration_ms = 1;
  {
    server::JobQueue q(qc, store, bus, fake.fn());
    q.start();
    ASSERT_TRUE(fake.wait_started(3));
  }
  EXPECT_EQ(fake.started(), (std::vector<std::string>{"000000000000000b", "000000000000000c",
                                                      "000000000000000a"}));
  fs::remove_all(dir);
}

}  // namespace
