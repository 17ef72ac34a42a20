// The settled-packing cache (api/prepared_cache.h): a job that reuses an earlier job's settled
// packing gives bitwise the results of settling itself; the key holds what settles and nothing
// else; a damaged entry is ignored and replaced; jobs that settle the same packing at once leave
// one whole entry; the size limit removes the least recently used.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "api/file_io.h"
#include "api/job_runner.h"
#include "api/job_schema.h"
#include "api/prepared_cache.h"
#include "api/scene_driver.h"
#include "tests/common/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json small_job(double wall_velocity) {
  return {{"scene", "earth_pressure"},
          {"params", {{"d50", 0.01}, {"count", 150}, {"length", 0.15}, {"height", 0.1},
                      {"wall_velocity", wall_velocity}, {"u_over_h_end", 0.01},
                      {"settle_max_time", 1.0}}},
          {"numerics", {{"threads", 1}}},
          {"output", {{"frames_at", json::array({0.01})}, {"frame_every", 0.0}}}};
}

struct Outcome {
  api::RunResult r;
  json series;
};

Outcome run_in(const json& job, const std::string& out, const std::string& cache, const std::string& id) {
  api::RunOptions opt;
  opt.out_dir = out;
  opt.prepared_dir = cache;
  opt.job_id = id;
  Outcome res;
  res.r = api::run_job(job, opt);
  std::string text;
  if (api::read_file(out + "/series.json", &text)) res.series = json::parse(text, nullptr, false);
  return res;
}

// every series column but the wall time, row by row
json physics_rows(const json& series) {
  json out = json::array();
  const json& cols = series["columns"];
  for (const json& row : series["rows"]) {
    json r = json::array();
    for (std::size_t k = 0; k < cols.size(); ++k)
      if (cols[k] != "wall_time") r.push_back(row[k]);
    out.push_back(r);
  }
  return out;
}

api::PreparedKey key_of(const json& job) {
  const json n = api::normalize_job(job);
  auto d = api::make_scene_driver(n["scene"]);
  EXPECT_EQ(d->build(n, api::PackingAccess{}), "");
  return api::prepared_key(n["scene"], d->preparation_key(n));
}

class PreparedCache : public demd_test::TempDirTest {};

TEST_F(PreparedCache, AReusedPackingGivesBitwiseTheRunThatSettles) {
  const std::string cache = dir_ + "/cache";
  // job A settles and stores; B (another wall speed) starts from A's packing; C settles itself
  const Outcome a = run_in(small_job(0.2), dir_ + "/a", cache, "job-a");
  ASSERT_EQ(a.r.status, api::RunResult::Status::kSucceeded) << a.r.error;
  EXPECT_EQ(a.r.summary["settled_packing"]["reused"], false);
  EXPECT_EQ(a.r.summary["settled_packing"]["stored"], true);
  std::vector<json> events;
  api::RunOptions opt;
  opt.out_dir = dir_ + "/b";
  opt.prepared_dir = cache;
  opt.job_id = "job-b";
  api::RunCallbacks cb;
  cb.on_progress = [&](const json& p) { events.push_back(p); };
  const api::RunResult b = api::run_job(small_job(0.1), opt, cb);
  ASSERT_EQ(b.status, api::RunResult::Status::kSucceeded) << b.error;
  const json& sp = b.summary["settled_packing"];
  EXPECT_EQ(sp["reused"], true);
  EXPECT_EQ(sp["from_job"], "job-a");
  EXPECT_EQ(sp["key"], a.r.summary["settled_packing"]["key"]);
  // the first progress event says so, at the end of settling
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.front()["phase"], "settle");
  EXPECT_EQ(events.front()["settled_packing"]["from_job"], "job-a");
  for (const json& e : events) EXPECT_NE(e["phase"] == "settle" && e["progress"] < 1.0, true) << e;

  const Outcome c = run_in(small_job(0.1), dir_ + "/c", "", "job-c");
  ASSERT_EQ(c.r.status, api::RunResult::Status::kSucceeded) << c.r.error;
  EXPECT_EQ(c.r.summary["settled_packing"]["reused"], false);
  EXPECT_EQ(c.r.summary["settled_packing"]["cache"], "off");
  std::string bs;
  ASSERT_TRUE(api::read_file(dir_ + "/b/series.json", &bs));
  const json b_series = json::parse(bs);
  ASSERT_GT(b_series["rows"].size(), 10u);
  EXPECT_EQ(physics_rows(b_series), physics_rows(c.series));  // bitwise, every sample
  EXPECT_EQ(b.summary["K_max"], c.r.summary["K_max"]);
  EXPECT_EQ(b.summary["settle"], c.r.summary["settle"]);  // e0, coordination, height, steps
  EXPECT_EQ(b.summary["e0"], c.r.summary["e0"]);
  // a job with the push's dampings changed settles to bitwise the same packing
  json d_job = small_job(0.1);
  d_job["numerics"]["damping"] = 0.0;
  d_job["numerics"]["contact_damping"] = 0.3;
  const Outcome d = run_in(d_job, dir_ + "/d", "", "job-d");
  ASSERT_EQ(d.r.status, api::RunResult::Status::kSucceeded) << d.r.error;
  EXPECT_EQ(d.r.summary["settle"], c.r.summary["settle"]);
  EXPECT_EQ(d.r.summary["e0"], c.r.summary["e0"]);
  EXPECT_EQ(d.r.summary["contacts_start"], c.r.summary["contacts_start"]);
  // B did not settle: fewer steps of its own than C
  EXPECT_LT(b.summary["steps"].get<long long>(), c.r.summary["steps"].get<long long>());
}

TEST(PreparedCacheKey, TheKeyHoldsWhatSettlesAndNothingElse) {
  const json base = small_job(0.2);
  const std::string k0 = key_of(base).id;
  auto with = [&](const std::string& ptr, const json& v) {
    json j = base;
    j[json::json_pointer(ptr)] = v;
    return key_of(j).id;
  };
  // what only the push, the output or the engine's threads read: the same packing
  EXPECT_EQ(with("/params/wall_velocity", 0.05), k0);
  EXPECT_EQ(with("/params/wall_ramp", 0.01), k0);
  EXPECT_EQ(with("/params/loading", json{{"mode", "adaptive"}}), k0);
  EXPECT_EQ(with("/params/mode", "active"), k0);
  EXPECT_EQ(with("/params/gamma", 15000.0), k0);
  EXPECT_EQ(with("/numerics/threads", 2), k0);
  EXPECT_EQ(with("/numerics/reuse_packing", false), k0);
  EXPECT_EQ(with("/output/frames_at", json::array({0.005})), k0);
  EXPECT_EQ(with("/numerics/preset", "fast"), k0);  // same time step, other wall speed
  // the push's dampings (the settling has its own, and no dashpot): the accurate preset's job
  // starts from the default job's packing
  EXPECT_EQ(with("/numerics/damping", 0.0), k0);
  EXPECT_EQ(with("/numerics/contact_damping", 0.3), k0);
  EXPECT_EQ(with("/numerics/preset", "accurate"), k0);
  // what the settling reads, or what sets the domain (u_over_h_end): another packing
  EXPECT_NE(with("/params/seed", 2), k0);
  EXPECT_NE(with("/params/count", 160), k0);
  EXPECT_NE(with("/params/settle_damping", 0.2), k0);
  EXPECT_NE(with("/params/settle_gravity_factor", 5.0), k0);
  EXPECT_NE(with("/params/material/E_c", 0.2e9), k0);
  EXPECT_NE(with("/numerics/dt_safety", 0.5), k0);
  EXPECT_NE(with("/params/u_over_h_end", 0.02), k0);
  // the key's text names the engine build
  EXPECT_NE(key_of(base).text.find(api::engine_build_id()), std::string::npos);
  EXPECT_EQ(std::string(api::engine_build_id()).size(), 16u);
}

TEST_F(PreparedCache, ADamagedEntryIsIgnoredAndReplaced) {
  const std::string cache = dir_ + "/cache";
  const api::PreparedKey k = key_of(small_job(0.2));
  ASSERT_TRUE(api::make_dirs(cache));
  api::PreparedCache pc(cache);
  // a half-written entry (a crash mid-write of a writer that did not rename) and a leftover
  // temporary file
  ASSERT_TRUE(api::write_atomic(pc.path(k), std::string(100, 'x')));
  ASSERT_TRUE(api::write_atomic(pc.path(k) + ".tmp-abcdef", std::string(50, 'y')));
  const Outcome a = run_in(small_job(0.2), dir_ + "/a", cache, "job-a");
  ASSERT_EQ(a.r.status, api::RunResult::Status::kSucceeded) << a.r.error;
  EXPECT_EQ(a.r.summary["settled_packing"]["reused"], false);
  EXPECT_EQ(a.r.summary["settled_packing"]["stored"], true);
  api::Checkpoint c;
  json info;
  ASSERT_TRUE(pc.load(k, &c, &info));
  EXPECT_EQ(info["from_job"], "job-a");
  // a flipped byte of the state: its hash no longer matches, the entry is not used
  std::string bytes;
  ASSERT_TRUE(api::read_file(pc.path(k), &bytes));
  bytes[bytes.size() - 1 - 8 * (c.baseline.rot_ref.size() + c.baseline.prev_x.size() +
                                c.baseline.prev_y.size()) - 3] ^= 0x10;
  ASSERT_TRUE(api::write_atomic(pc.path(k), bytes));
  EXPECT_FALSE(pc.load(k, &c, &info));
  // an entry of another key's text under this id (a collision) is not used either
  api::PreparedKey other = k;
  other.text += " ";
  ASSERT_EQ(pc.store(k, api::Checkpoint{}, "job-x"), "");
  EXPECT_TRUE(pc.load(k, &c, &info));
  EXPECT_FALSE(pc.load(other, &c, &info));
}

TEST_F(PreparedCache, JobsThatSettleTheSamePackingAtOnceLeaveOneWholeEntry) {
  const std::string cache = dir_ + "/cache";
  Outcome r1, r2;
  std::thread t1([&] { r1 = run_in(small_job(0.2), dir_ + "/1", cache, "job-1"); });
  std::thread t2([&] { r2 = run_in(small_job(0.1), dir_ + "/2", cache, "job-2"); });
  t1.join();
  t2.join();
  ASSERT_EQ(r1.r.status, api::RunResult::Status::kSucceeded) << r1.r.error;
  ASSERT_EQ(r2.r.status, api::RunResult::Status::kSucceeded) << r2.r.error;
  EXPECT_EQ(r1.r.summary["settle"], r2.r.summary["settle"]);
  // one entry, whole, from one of them; no temporary file left
  int entries = 0, temps = 0;
  for (const auto& e : fs::directory_iterator(cache)) {
    entries += e.path().extension() == ".ckpt";
    temps += e.path().filename().string().find(".tmp") != std::string::npos;
  }
  EXPECT_EQ(entries, 1);
  EXPECT_EQ(temps, 0);
  const Outcome r3 = run_in(small_job(0.1), dir_ + "/3", cache, "job-3");
  ASSERT_EQ(r3.r.status, api::RunResult::Status::kSucceeded) << r3.r.error;
  EXPECT_EQ(r3.r.summary["settled_packing"]["reused"], true);
  const std::string from = r3.r.summary["settled_packing"]["from_job"];
  EXPECT_TRUE(from == "job-1" || from == "job-2") << from;
  EXPECT_EQ(physics_rows(r3.series), physics_rows(r2.series));
}

TEST_F(PreparedCache, AJobMayAskToSettleItself) {
  const std::string cache = dir_ + "/cache";
  ASSERT_EQ(run_in(small_job(0.2), dir_ + "/a", cache, "job-a").r.status,
            api::RunResult::Status::kSucceeded);
  json job = small_job(0.2);
  job["numerics"]["reuse_packing"] = false;
  const Outcome b = run_in(job, dir_ + "/b", cache, "job-b");
  ASSERT_EQ(b.r.status, api::RunResult::Status::kSucceeded) << b.r.error;
  EXPECT_EQ(b.r.summary["settled_packing"]["reused"], false);
  EXPECT_NE(b.r.summary["settled_packing"]["cache"].get<std::string>().find("reuse_packing"),
            std::string::npos);
}

TEST_F(PreparedCache, TheSizeLimitRemovesTheLeastRecentlyUsed) {
  api::PreparedCache pc(dir_, 2500);  // room for two entries of ~1 kB
  api::Checkpoint c;
  c.state = std::string(900, 's');
  auto key = [](int i) { return api::prepared_key("test", json{{"i", i}}); };
  ASSERT_EQ(pc.store(key(1), c, "a"), "");
  ASSERT_EQ(pc.store(key(2), c, "b"), "");
  // entry 1 used after 2 was stored: 2 is then the least recently used
  fs::last_write_time(pc.path(key(2)), fs::file_time_type::clock::now() - std::chrono::hours(2));
  api::Checkpoint got;
  json info;
  ASSERT_TRUE(pc.load(key(1), &got, &info));
  ASSERT_EQ(pc.store(key(3), c, "c"), "");
  EXPECT_TRUE(pc.load(key(1), &got, &info));
  EXPECT_FALSE(pc.load(key(2), &got, &info));
  EXPECT_TRUE(pc.load(key(3), &got, &info));
}

}  // namespace
