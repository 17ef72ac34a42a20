// job_runner_test.cc: jobs run end to end through run_job(): files, summary, HDF5, resume.
#include "api/job_runner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "api/result_file.h"
#include "tests/common/temp_dir.h"

namespace api {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string temp_dir(const std::string& name) {
  return demd_test::make_temp_dir("runner-" + name).string();
}

json read_json(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return json::parse(ss.str());
}

// A tiny earth-pressure job: ~150 grains of d50 = 1 cm, short settling and push.
json tiny_earth_pressure() {
  return {{"scene", "earth_pressure"},
          {"params", {{"d50", 0.01}, {"count", 150}, {"length", 0.15}, {"height", 0.1},
                      {"wall_velocity", 0.2}, {"u_over_h_end", 0.03}, {"settle_max_time", 1.0}}},
          {"output", {{"frames_at", {0.01, 0.03}}, {"frame_every", 0.0}, {"series_every", 0.001}}}};
}

TEST(JobRunner, BoxSettleWritesSummaryAndFiles) {
  const std::string out = temp_dir("box");
  json job = {{"scene", "box_settle"},
              {"params", {{"count", 100}, {"box", {0.02, 0.04, 0.02}}, {"duration", 0.02}}}};
  RunOptions opt;
  opt.out_dir = out;
  int progress_calls = 0;
  RunCallbacks cb;
  cb.on_progress = [&](const json&) { ++progress_calls; };
  RunResult r = run_job(job, opt, cb);
  ASSERT_EQ(r.status, RunResult::Status::kSucceeded) << r.error;
  EXPECT_EQ(r.summary["particles"], 100);
  EXPECT_GT(r.summary["steps"].get<int64_t>(), 100);
  EXPECT_GT(r.summary["particle_steps_per_s"].get<double>(), 0);
  EXPECT_GE(progress_calls, 1);
  for (const char* f : {"job.json", "series.json", "summary.json", "result.h5", "result.xdmf", "frames/index.json"})
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  EXPECT_FALSE(fs::exists(out + "/checkpoint.bin"));
  // the series holds the columns every scene has, and none of the earth-pressure scene's
  const json cols = read_json(out + "/series.json")["columns"];
  EXPECT_EQ(cols.front(), "contacts") << cols.dump();
  for (const char* c : {"u_over_h", "K", "wall_force_x", "wall_force_y"})
    EXPECT_EQ(std::find(cols.begin(), cols.end(), c), cols.end()) << c;
  EXPECT_FALSE(r.summary.contains("K_max"));
  fs::remove_all(out);
}

TEST(JobRunner, TinyEarthPressureRunCompletesWithResultFile) {
  const std::string out = temp_dir("ep");
  RunOptions opt;
  opt.out_dir = out;
  // frame events: each frame once, in order, on the thread that runs the job (the frames'
  // analyses and files run on the runner's output thread), each after its files were written
  std::vector<int> events;
  bool same_thread = true, files_there = true;
  const std::thread::id caller = std::this_thread::get_id();
  RunCallbacks cb;
  cb.on_frame = [&](const json& e) {
    events.push_back(e["frame"].get<int>());
    same_thread = same_thread && std::this_thread::get_id() == caller;
    char dir[16];
    std::snprintf(dir, sizeof dir, "%06d", events.back());
    for (const char* name : {"particles", "contacts", "rotation", "void_ratio", "vortices"})
      files_there = files_there && fs::exists(out + "/frames/" + dir + "/" + name + ".json");
  };
  RunResult r = run_job(tiny_earth_pressure(), opt, cb);
  ASSERT_EQ(r.status, RunResult::Status::kSucceeded) << r.error;
  EXPECT_EQ(events, (std::vector<int>{0, 1, 2}));
  EXPECT_TRUE(same_thread);
  EXPECT_TRUE(files_there);
  const json& s = r.summary;
  EXPECT_GT(s["K_max"].get<double>(), 0);
  // the push ends at u/h = 0.03, before the residual window (u/h 0.10-0.15): no residual K
  EXPECT_TRUE(s["K_residual"].is_null()) << s.dump();
  EXPECT_NE(s.value("K_residual_reason", std::string()).find("0.10-0.15"), std::string::npos);
  EXPECT_GT(s["contacts_start"].get<double>(), 100);
  EXPECT_GT(s["e0"].get<double>(), 0);
  EXPECT_TRUE(s["settle"]["reached_equilibrium"].get<bool>()) << s.dump();
  // the last frame's zones wherever they form (core/analysis_zones.h): a list, each zone with
  // its ends, inclination, thickness and mean rotation; the scans from the wall stay beside it
  const json& sh = s["shear_final"];
  ASSERT_TRUE(sh["zones"].is_array()) << sh.dump();
  for (const json& z : sh["zones"]) {
    for (const char* k : {"sign", "start", "end", "length_m", "inclination_deg", "thickness_fwhm_m",
                          "thickness_m", "mean_deg", "significance", "points"})
      EXPECT_TRUE(z.contains(k)) << k << " " << z.dump();
    EXPECT_EQ(z["start"].size(), 2u);
  }
  EXPECT_TRUE(sh["curved"].contains("inclination_deg"));
  // where the wall time went: both phases took time, frames and series were timed as output,
  // and the parts fit in the total
  const json& tm = s["timing_s"];
  const double total = tm["total"];
  EXPECT_GT(tm["settle"].get<double>(), 0);
  EXPECT_GT(tm["push"].get<double>(), 0);
  EXPECT_GT(tm["analysis_output"].get<double>(), 0);
  EXPECT_GT(tm["result_file"].get<double>(), 0);
  EXPECT_GT(tm["analysis_output_background"].get<double>(), 0);  // the three frames' own time
  EXPECT_NEAR(tm["settle"].get<double>() + tm["push"].get<double>(), s["wall_s"].get<double>(), 1e-6);
  EXPECT_LE(tm["analysis_output"].get<double>() + tm["result_file"].get<double>(), total);
  EXPECT_NEAR(s["analysis_output_fraction"].get<double>(),
              (tm["analysis_output"].get<double>() + tm["result_file"].get<double>()) / total, 1e-12);
  EXPECT_EQ(read_json(out + "/summary.json")["timing_s"], tm);
  // the series: K is derived from the wall force, K = 2 E_h / (gamma h^2 d50)
  ResultSeries rs;
  std::string err;
  ASSERT_TRUE(read_result_series(out + "/result.h5", &rs, &err)) << err;
  int ik = -1, ifx = -1, iu = -1;
  for (std::size_t k = 0; k < rs.names.size(); ++k) {
    if (rs.names[k] == "K") ik = static_cast<int>(k);
    if (rs.names[k] == "wall_force_x") ifx = static_cast<int>(k);
    if (rs.names[k] == "u_over_h") iu = static_cast<int>(k);
  }
  ASSERT_GE(ik, 0); ASSERT_GE(ifx, 0); ASSERT_GE(iu, 0);
  ASSERT_GT(rs.columns[ik].size(), 20u);
  for (std::size_t r2 = 0; r2 < rs.columns[ik].size(); ++r2) {
    const double K = 2 * std::abs(rs.columns[ifx][r2]) / (16750.0 * 0.1 * 0.1 * 0.01);
    ASSERT_NEAR(rs.columns[ik][r2], K, 1e-9 * (1 + K));
    ASSERT_TRUE(std::isfinite(rs.columns[ik][r2]));
  }
  EXPECT_NEAR(rs.columns[iu].back(), 0.03, 0.002);
  // frames: the settled packing plus the two requested
  std::vector<int> frames;
  ASSERT_TRUE(read_frame_indices(out + "/result.h5", &frames, &err)) << err;
  EXPECT_EQ(frames.size(), 3u);
  dem::Frame f;
  ASSERT_TRUE(read_frame(out + "/result.h5", -1, &f, &err)) << err;
  EXPECT_GT(f.size(), 100u);
  EXPECT_NEAR(f.u_over_h, 0.03, 0.002);
  FrameExtras ex;
  ASSERT_TRUE(read_frame_extras(out + "/result.h5", -1, &ex, &err)) << err;
  EXPECT_EQ(ex.grids.size(), 2u);
  EXPECT_TRUE(fs::exists(out + "/result.xdmf"));
  // every field the daemon serves exists for the last frame
  for (const char* name : {"particles", "contacts", "rotation", "void_ratio"})
    EXPECT_TRUE(fs::exists(out + "/frames/000002/" + std::string(name) + ".json")) << name;
  fs::remove_all(out);
}

// A frame is analysed and written on the output thread where the steps run on one thread, and on
// the run's own threads where they run on all: both give the same files, byte for byte.
TEST(JobRunner, FramesOnTheOutputThreadOrTheRunsThreadsAreTheSame) {
  const std::string a = temp_dir("beside"), b = temp_dir("inline");
  RunOptions oa;
  oa.out_dir = a;
  ASSERT_EQ(run_job(tiny_earth_pressure(), oa).status, RunResult::Status::kSucceeded);
  json two = tiny_earth_pressure();
  two["numerics"]["threads"] = 2;
  RunOptions ob;
  ob.out_dir = b;
  ob.threads = 2;
  ASSERT_EQ(run_job(two, ob).status, RunResult::Status::kSucceeded);
  auto text = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  for (const char* f : {"frames/index.json", "frames/000001/particles.json", "frames/000001/contacts.json",
                        "frames/000002/rotation.json", "frames/000002/void_ratio.json", "frames/000002/vortices.json"}) {
    const std::string ta = text(a + "/" + f);
    EXPECT_FALSE(ta.empty()) << f;
    EXPECT_EQ(ta, text(b + "/" + f)) << f;
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

// A layer between side walls whose settled body stands above the wall and is trimmed: the
// grains kept are rebuilt at their own depth (rebuilt at z = 0, neighbours overlapped by more
// than their radius and the stability guard stopped the job).
TEST(JobRunner, TrimmedLayerBetweenSideWallsKeepsTheGrainsDepths) {
  const std::string out = temp_dir("walls_trim");
  json job = tiny_earth_pressure();
  job["params"]["layer"] = "walls";
  job["params"]["d50"] = 0.005;
  job["params"]["count"] = 400;
  job["params"]["length"] = 0.1;
  job["params"]["height"] = 0.05;  // the 400 grains stand higher than this
  job["params"]["u_over_h_end"] = 0.01;
  job["output"]["frames_at"] = {0.01};
  RunOptions opt;
  opt.out_dir = out;
  RunResult r = run_job(job, opt);
  ASSERT_EQ(r.status, RunResult::Status::kSucceeded) << r.error;
  EXPECT_GT(r.summary["settle"]["grains_removed_above_h"].get<int64_t>(), 0) << r.summary.dump();
  EXPECT_EQ(r.summary["step_variant"].get<std::string>().rfind("3d", 0), 0u);
  fs::remove_all(out);
}

// params.wall_ramp: the wall starts from rest, v = V sqrt(u / u_ramp) (from 5% of V), so it
// reaches u_ramp in about 2 u_ramp / V (1.95 with the 5% start) and then moves at V.
TEST(JobRunner, WallRampDelaysThePushByTheRampTime) {
  auto push_time = [](double ramp) {
    json job = tiny_earth_pressure();
    job["params"]["wall_ramp"] = ramp;
    const std::string out = temp_dir("ramp" + std::to_string(static_cast<int>(ramp * 1000)));
    RunOptions opt;
    opt.out_dir = out;
    RunResult r = run_job(job, opt);
    EXPECT_EQ(r.status, RunResult::Status::kSucceeded) << r.error;
    const json sj = read_json(out + "/series.json");
    int it = -1;
    for (std::size_t k = 0; k < sj["columns"].size(); ++k)
      if (sj["columns"][k] == "time") it = static_cast<int>(k);
    EXPECT_GE(it, 0);
    const json& rows = sj["rows"];
    const double t = rows.back()[it].get<double>() - rows.front()[it].get<double>();
    fs::remove_all(out);
    return t;
  };
  const double V = 0.2, h = 0.1, u_end = 0.03 * h, u_r = 0.01 * h;
  EXPECT_NEAR(push_time(0.0) / (u_end / V), 1.0, 0.03);
  EXPECT_NEAR(push_time(0.01) / ((1.95 * u_r + (u_end - u_r)) / V), 1.0, 0.03);
}

TEST(JobRunner, ResumedRunMatchesUninterruptedRun) {
  const std::string a = temp_dir("full"), b = temp_dir("resumed");
  // a push long after its first frame (u/h 0.01 of 0.08), so that the cancel sent at that
  // frame's event lands in the push even when the output thread writes the frame late
  json job = tiny_earth_pressure();
  job["params"]["u_over_h_end"] = 0.08;
  RunOptions oa;
  oa.out_dir = a;
  RunResult ra = run_job(job, oa);
  ASSERT_EQ(ra.status, RunResult::Status::kSucceeded) << ra.error;

  // cancel in the middle of the push, then resume from the checkpoint written on cancel
  std::atomic<bool> cancel{false};
  RunOptions ob;
  ob.out_dir = b;
  ob.cancel = &cancel;
  RunCallbacks cb;
  cb.on_frame = [&](const json& e) { if (e["frame"] == 1) cancel = true; };
  // it must stop in the middle of the push, so that the resume below has steps left to do. The
  // frame event comes once the output thread has written the frame; should that come after the
  // last step on a loaded machine, it tries again, up to five times
  bool mid_push = false;
  for (int attempt = 0; attempt < 5 && !mid_push; ++attempt) {
    fs::remove_all(b);
    cancel = false;
    RunResult rb = run_job(job, ob, cb);
    ASSERT_NE(rb.status, RunResult::Status::kFailed) << rb.error;
    mid_push = rb.status == RunResult::Status::kCancelled && fs::exists(b + "/checkpoint.bin") &&
               read_json(b + "/series.json")["rows"].size() < read_json(a + "/series.json")["rows"].size();
  }
  ASSERT_TRUE(mid_push) << "in five tries the cancel never came before the push ended";
  cancel = false;
  ob.resume = true;
  RunResult rc = run_job(job, ob);
  ASSERT_EQ(rc.status, RunResult::Status::kSucceeded) << rc.error;
  EXPECT_TRUE(rc.summary["resumed"].get<bool>());
  for (const char* k : {"K_max", "u_over_h_at_K_max", "contacts_end", "steps", "e0"})
    EXPECT_EQ(ra.summary[k], rc.summary[k]) << k;
  const json sa = read_json(a + "/series.json"), sb = read_json(b + "/series.json");
  ASSERT_EQ(sa["rows"].size(), sb["rows"].size());
  const std::size_t wall_col = sa["columns"].size() - 1;  // wall_time differs, nothing else
  for (std::size_t r = 0; r < sa["rows"].size(); ++r)
    for (std::size_t c = 0; c < wall_col; ++c) ASSERT_EQ(sa["rows"][r][c], sb["rows"][r][c]) << r << "," << c;
  EXPECT_EQ(read_json(a + "/frames/000002/particles.json"), read_json(b + "/frames/000002/particles.json"));
  // the result files hold the same analyses: the uninterrupted run wrote the ones made when each
  // frame was taken, the resumed one analysed its first two frames again from their files
  for (int fr = 0; fr < 3; ++fr) {
    FrameExtras ea, eb;
    std::string err;
    ASSERT_TRUE(read_frame_extras(a + "/result.h5", fr, &ea, &err)) << err;
    ASSERT_TRUE(read_frame_extras(b + "/result.h5", fr, &eb, &err)) << err;
    EXPECT_EQ(ea.chain_id, eb.chain_id) << fr;
    EXPECT_EQ(ea.contact_strong, eb.contact_strong) << fr;
    EXPECT_EQ(ea.shear_json, eb.shear_json) << fr;
    EXPECT_EQ(ea.vortices_json, eb.vortices_json) << fr;
    ASSERT_EQ(ea.grids.size(), eb.grids.size()) << fr;
    for (std::size_t g = 0; g < ea.grids.size(); ++g) EXPECT_EQ(ea.grids[g].values, eb.grids[g].values) << fr;
    // and the same grains and contacts: kept in memory (a) or read back from the frame's files (b)
    dem::Frame fa, fb;
    ASSERT_TRUE(read_frame(a + "/result.h5", fr, &fa, &err)) << err;
    ASSERT_TRUE(read_frame(b + "/result.h5", fr, &fb, &err)) << err;
    EXPECT_EQ(fa.x, fb.x) << fr;
    EXPECT_EQ(fa.omega_deg, fb.omega_deg) << fr;
    EXPECT_EQ(fa.dx, fb.dx) << fr;
    EXPECT_EQ(fa.fn, fb.fn) << fr;
    EXPECT_EQ(fa.ci, fb.ci) << fr;
    EXPECT_EQ(fa.u_over_h, fb.u_over_h) << fr;
  }
  // a checkpoint continues only its own job: another job refuses to resume from it
  run_job(job, ob, cb);
  cancel = false;
  json other = tiny_earth_pressure();
  other["params"]["seed"] = 99;
  RunResult rd = run_job(other, ob);
  EXPECT_EQ(rd.status, RunResult::Status::kFailed);
  EXPECT_NE(rd.error.find("holds a different job"), std::string::npos) << rd.error;
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(JobRunner, InvalidJobFailsWithTheFieldNamed) {
  RunOptions opt;
  opt.out_dir = temp_dir("bad");
  RunResult r = run_job({{"scene", "earth_pressure"}, {"params", {{"d50", -1}}}}, opt);
  EXPECT_EQ(r.status, RunResult::Status::kFailed);
  EXPECT_NE(r.error.find("/params/d50"), std::string::npos) << r.error;
}

// A frame whose files cannot be written (here a plain file stands where the frame's folder goes)
// fails the job with the path named, and the frames before it are kept; the frame's output
// runs on the runner's output thread, whose exception reaches the run.
TEST(JobRunner, AFrameThatCannotBeWrittenFailsTheJobWithThePath) {
  const std::string out = temp_dir("unwritable");
  fs::create_directories(out + "/frames");
  { std::ofstream f(out + "/frames/000001"); f << "in the way\n"; }
  RunOptions opt;
  opt.out_dir = out;
  RunResult r = run_job(tiny_earth_pressure(), opt);
  EXPECT_EQ(r.status, RunResult::Status::kFailed);
  EXPECT_NE(r.error.find("frames/000001"), std::string::npos) << r.error;
  EXPECT_EQ(r.error.rfind("output: cannot", 0), 0u) << r.error;  // named as an output failure
  EXPECT_TRUE(fs::exists(out + "/frames/000000/particles.json"));
  EXPECT_FALSE(fs::exists(out + "/result.h5"));
  fs::remove_all(out);
}

TEST(JobRunner, BadPackingFileFailsWithTheLine) {
  const std::string out = temp_dir("pack");
  fs::create_directories(out);
  {
    std::ofstream f(out + "/p.csv");
    f << "x,y,z,r\n0.05,0.05,0,0.004\n0.06,abc,0,0.004\n";
  }
  json job = tiny_earth_pressure();
  job["params"]["packing"] = out + "/p.csv";
  RunOptions opt;
  opt.out_dir = out + "/run";
  RunResult r = run_job(job, opt);
  EXPECT_EQ(r.status, RunResult::Status::kFailed);
  EXPECT_NE(r.error.find(":3"), std::string::npos) << r.error;
  fs::remove_all(out);
}

}  // namespace
}  // namespace api
