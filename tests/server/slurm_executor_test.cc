// The Slurm executor's decisions against stand-ins of sbatch, squeue and scancel (shell scripts
// in a temporary folder that answer what the test writes into it), so that they are tested
// where no Slurm is installed: the message of each way a Slurm job can end, progress read from
// the run's files, cancel through scancel, a shutdown that leaves the Slurm job alone, and the
// re-attachment after a restart (by the recorded id, by the job's name, or from the files when
// Slurm no longer knows the job). tests/slurm/slurm_executor_test.py runs it against a real Slurm.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <thread>

#include "server/slurm_executor.h"
#include "tests/common/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Status = api::RunResult::Status;

void write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << s;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// True once pred() holds, checked every 20 ms for up to 10 s.
template <class Pred>
bool eventually(Pred pred) {
  for (int k = 0; k < 500; ++k) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

// A folder of stand-in Slurm commands and a job store with one job, 00000000000000ab.
//   sbatch   logs its arguments to calls, prints SUBMIT_ID
//   squeue   the check (-u) prints nothing; a name query (-n) prints the file byname; a state
//            query prints the file state ("ID|STATE|REASON|EXIT|"), or fails as Slurm does for
//            unknown ids when that file says "unknown"
//   scancel  logs its call and writes the state CANCELLED
class SlurmExecutorFake : public ::testing::Test {
 protected:
  const std::string id = "00000000000000ab";
  fs::path dir, bin, job_dir;
  std::unique_ptr<server::JobStore> store;

  void SetUp() override {
    dir = demd_test::make_temp_dir("slurm-fake");
    bin = dir / "bin";
    job_dir = dir / "data" / "jobs" / id;
    const std::string d = dir.string();
    write(bin / "sbatch", "#!/bin/sh\necho sbatch \"$@\" >> " + d + "/calls\ncat " + d + "/submit_id\n");
    write(bin / "squeue",
          "#!/bin/sh\ncase \"$*\" in *' -u '*' -n '*) cat " + d + "/byname 2>/dev/null; exit 0;;\n"
          "*' -u '*) exit 0;; esac\n"
          "if [ \"$(cat " + d + "/state)\" = unknown ]; then\n"
          "  echo 'slurm_load_jobs error: Invalid job id specified' >&2; exit 1; fi\n"
          "cat " + d + "/state\n");
    write(bin / "scancel", "#!/bin/sh\necho scancel \"$@\" >> " + d + "/calls\n"
                           "echo \"$1|CANCELLED|None|0|\" > " + d + "/state.scancel && mv " + d +
                           "/state.scancel " + d + "/state\n");
    for (const char* c : {"sbatch", "squeue", "scancel"})
      fs::permissions(bin / c, fs::perms::owner_all);
    write(dir / "submit_id", "123\n");
    write(dir / "state", "123|PENDING|None|0|\n");
    store = std::make_unique<server::JobStore>((dir / "demd.sqlite").string());
  }
  void TearDown() override {
    store.reset();
    if (!HasFailure()) fs::remove_all(dir);
  }

  void add_record(bool resume, json executor) {
    server::JobRecord r;
    r.id = id;
    r.seq = store->next_seq();
    r.state = server::JobState::kRunning;
    r.job = {{"scene", "box_settle"}};
    r.resume = resume;
    r.executor = std::move(executor);
    store->insert(r);
  }
  server::SlurmConfig config() const {
    server::SlurmConfig c;
    c.bin_dir = bin.string();
    c.dem_bin = "/bin/true";
    c.poll_s = 0.05;
    c.summary_wait_s = 0.5;
    c.time_limit_s = 90;
    return c;
  }
  // written to a temporary name and renamed, as Slurm answers whole: the stand-in squeue must
  // never read the file half-written (an empty answer reads as a job Slurm no longer knows)
  void set_state(const std::string& line) {
    write(dir / "state.tmp", line + "\n");
    fs::rename(dir / "state.tmp", dir / "state");
  }
  std::string calls() const { return read(dir / "calls"); }

  // Runs the job on a thread; the test changes the stand-ins' answers meanwhile.
  struct Run {
    std::atomic<bool> cancel{false};
    std::atomic<int> progress{0};
    std::future<api::RunResult> result;
  };
  void start(server::SlurmExecutor& ex, Run& run) {
    api::RunOptions o;
    o.out_dir = job_dir.string();
    o.cancel = &run.cancel;
    o.resume = store->get(id)->resume;
    api::RunCallbacks cb;
    cb.on_progress = [&run](const json& p) {
      if (p.value("step", 0) > 0) ++run.progress;
    };
    server::RunFn fn = ex.run_fn();
    json job = store->get(id)->job;
    run.result = std::async(std::launch::async, [fn, job, o, cb] { return fn(job, o, cb); });
  }
  static api::RunResult wait(Run& run) {
    if (run.result.wait_for(std::chrono::seconds(20)) != std::future_status::ready)
      ADD_FAILURE() << "the run did not end within 20 s";
    return run.result.get();
  }
};

TEST_F(SlurmExecutorFake, CheckFindsTheCommandsAndTheDemBinary) {
  server::SlurmExecutor ok(config(), *store);
  EXPECT_EQ(ok.check(), "");
  server::SlurmConfig c = config();
  c.dem_bin = "relative/dem";
  server::SlurmExecutor bad_dem(c, *store);
  EXPECT_NE(bad_dem.check().find("absolute path"), std::string::npos);
  c = config();
  c.bin_dir = (dir / "nowhere").string();
  server::SlurmExecutor no_bin(c, *store);
  EXPECT_NE(no_bin.check().find("--slurm-bin-dir"), std::string::npos);
}

TEST_F(SlurmExecutorFake, SubmitsRecordsFollowsAndSucceeds) {
  add_record(false, nullptr);
  server::SlurmExecutor ex(config(), *store);
  Run run;
  start(ex, run);
  ASSERT_TRUE(eventually([&] { return store->get(id)->executor.is_object(); }));
  const json rec = store->get(id)->executor;
  EXPECT_EQ(rec.value("slurm_job_id", 0), 123);
  EXPECT_EQ(rec.value("time_limit_s", 0), 120);  // 90 s: whole minutes, rounded up
  const std::string script = read(job_dir / "slurm.sh");
  EXPECT_NE(script.find("#SBATCH --time=0-00:02:00"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --job-name=demd-" + id), std::string::npos);
  EXPECT_EQ(script.find("--resume"), std::string::npos);
  set_state("123|RUNNING|None|0|");
  write(job_dir / "progress.json", json{{"phase", "run"}, {"step", 10}}.dump());
  EXPECT_TRUE(eventually([&] { return run.progress.load() >= 1; }));
  write(job_dir / "summary.json", json{{"steps", 99}}.dump());
  set_state("123|COMPLETED|None|0|");
  api::RunResult r = wait(run);
  EXPECT_EQ(r.status, Status::kSucceeded) << r.error;
  EXPECT_EQ(r.summary["steps"], 99);
}

TEST_F(SlurmExecutorFake, EachEndOfASlurmJobSaysWhatHappened) {
  struct Case {
    std::string state_line, expect;
  };
  const Case cases[] = {
      {"123|TIMEOUT|TimeLimit|0|", "reached its time limit (TIMEOUT; 120 s): raise demd --slurm-time"},
      {"123|OUT_OF_MEMORY|OutOfMemory|9|", "ended OUT_OF_MEMORY (exit code 0:9, OutOfMemory)"},
      {"123|NODE_FAIL|NodeDown|0|", "ended NODE_FAIL (exit code 0:0, NodeDown)"},
      {"123|FAILED|NonZeroExitCode|256|", "ended FAILED (exit code 1:0, NonZeroExitCode): it blew up"},
      {"123|CANCELLED|None|0|", "was cancelled outside demd"},
      {"123|COMPLETED|None|0|", "completed without writing"},
  };
  server::SlurmConfig c = config();
  for (const Case& k : cases) {
    store->remove(id);
    fs::remove_all(job_dir);
    add_record(false, nullptr);
    server::SlurmExecutor ex(c, *store);
    Run run;
    set_state("123|RUNNING|None|0|");
    start(ex, run);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    write(job_dir / "slurm-123.out", "line one\ndem: run failed: it blew up\n");
    set_state(k.state_line);
    api::RunResult r = wait(run);
    EXPECT_EQ(r.status, Status::kFailed) << k.state_line;
    EXPECT_NE(r.error.find(k.expect), std::string::npos) << k.state_line << ": " << r.error;
    EXPECT_NE(r.error.find("slurm-123.out"), std::string::npos) << r.error;
  }
}

TEST_F(SlurmExecutorFake, CancelRunsScancelAndShutdownLeavesTheJob) {
  add_record(false, nullptr);
  {
    server::SlurmExecutor ex(config(), *store);
    Run run;
    set_state("123|RUNNING|None|0|");
    start(ex, run);
    ASSERT_TRUE(eventually([&] { return store->get(id)->executor.is_object(); }));
    run.cancel = true;
    EXPECT_EQ(wait(run).status, Status::kCancelled);
    EXPECT_NE(calls().find("scancel 123"), std::string::npos) << calls();
  }
  fs::remove(dir / "calls");
  set_state("123|RUNNING|None|0|");
  server::SlurmExecutor ex(config(), *store);  // the record holds 123: re-attached, not submitted
  Run run;
  start(ex, run);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ex.detach();
  run.cancel = true;
  EXPECT_EQ(wait(run).status, Status::kCancelled);
  EXPECT_EQ(calls(), "");  // neither sbatch nor scancel
}

TEST_F(SlurmExecutorFake, RestartReattachesByIdByNameOrFromTheFiles) {
  // by the recorded id: no sbatch
  add_record(true, {{"kind", "slurm"}, {"slurm_job_id", 77}});
  write(dir / "state", "77|RUNNING|None|0|\n");
  {
    server::SlurmExecutor ex(config(), *store);
    Run run;
    start(ex, run);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    write(job_dir / "summary.json", json{{"steps", 5}}.dump());
    set_state("77|COMPLETED|None|0|");
    EXPECT_EQ(wait(run).status, Status::kSucceeded);
    EXPECT_EQ(calls(), "");
  }
  // Slurm no longer knows it, but its summary is there: succeeded, no sbatch
  set_state("unknown");
  {
    server::SlurmExecutor ex(config(), *store);
    Run run;
    start(ex, run);
    EXPECT_EQ(wait(run).status, Status::kSucceeded);
    EXPECT_EQ(calls(), "");
  }
  // Slurm no longer knows it and there is no summary: submitted again, --resume from its
  // checkpoint
  fs::remove(job_dir / "summary.json");
  write(job_dir / "checkpoint.bin", "x");
  {
    server::SlurmExecutor ex(config(), *store);
    Run run;
    start(ex, run);
    EXPECT_TRUE(eventually([&] { return calls().find("sbatch --parsable") != std::string::npos; }));
    EXPECT_TRUE(eventually([&] { return store->get(id)->executor.value("slurm_job_id", 0) == 123; }));
    EXPECT_NE(read(job_dir / "slurm.sh").find(" --resume"), std::string::npos);
    run.cancel = true;
    wait(run);
  }
  // no recorded id (a crash between sbatch and the record): found by the job's name
  store->remove(id);
  add_record(true, nullptr);
  fs::remove(dir / "calls");
  write(dir / "byname", "88\n");
  write(job_dir / "summary.json", json{{"steps", 6}}.dump());
  set_state("88|COMPLETED|None|0|");
  server::SlurmExecutor ex(config(), *store);
  Run run;
  start(ex, run);
  EXPECT_EQ(wait(run).status, Status::kSucceeded);
  EXPECT_EQ(calls(), "");
  EXPECT_EQ(store->get(id)->executor.value("slurm_job_id", 0), 88);
}

}  // namespace
