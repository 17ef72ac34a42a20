// The earth-pressure scene's loadings (params.loading): constant, adaptive and stepwise, on a
// small body; what each promises of the wall and of the samples.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>

#include <filesystem>
#include <cmath>

#include "api/file_io.h"
#include "api/job_runner.h"
#include "api/job_schema.h"
#include "api/k_error.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string out_dir(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("demd_loading_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p.string();
}

json small_job(const json& loading) {
  return {{"scene", "earth_pressure"},
          {"params", {{"d50", 0.01}, {"count", 150}, {"length", 0.15}, {"height", 0.1},
                      {"wall_velocity", 0.2}, {"u_over_h_end", 0.01}, {"settle_max_time", 1.0},
                      {"loading", loading}}},
          {"numerics", {{"threads", 1}}},
          {"output", {{"frames_at", json::array({0.01})}, {"frame_every", 0.0}}}};
}

struct LoadingRun {
  api::RunResult r;
  json series;
  std::size_t col(const std::string& name) const {
    const auto& c = series["columns"];
    for (std::size_t k = 0; k < c.size(); ++k)
      if (c[k] == name) return k;
    return c.size();
  }
};

LoadingRun run(const std::string& name, const json& loading) {
  LoadingRun out;
  api::RunOptions opt;
  opt.out_dir = out_dir(name);
  out.r = api::run_job(small_job(loading), opt);
  std::string text;
  api::read_file(opt.out_dir + "/series.json", &text);
  out.series = json::parse(text, nullptr, false);
  fs::remove_all(opt.out_dir);
  return out;
}

TEST(Loading, StepwiseSamplesEachStepAtEquilibrium) {
  LoadingRun s = run("stepwise", {{"mode", "stepwise"}, {"step", 0.002}, {"unbalanced", 0.02},
                           {"max_hold", 0.05}});
  ASSERT_EQ(s.r.status, api::RunResult::Status::kSucceeded) << s.r.error;
  const json& ld = s.r.summary["loading"];
  EXPECT_EQ(ld["mode"], "stepwise");
  EXPECT_EQ(ld["holds"], 5);  // u/h 0.002, 0.004, ..., 0.010
  EXPECT_GT(ld["hold_time_s"].get<double>(), 0);
  // one sample per step's end, at the step, with the wall standing and (unless the hold ran to
  // max_hold, counted) the body in balance
  const std::size_t iu = s.col("u_over_h"), ib = s.col("unbalanced");
  int pushed = 0, out_of_balance = 0;
  for (const auto& row : s.series["rows"]) {
    const double u = row[iu];
    if (u <= 0) continue;
    ++pushed;
    // at the step, to within the wall's travel in one time step (the last step of a move
    // may pass the stop by less than that)
    EXPECT_NEAR(u / 0.002, std::round(u / 0.002), 0.01) << u;
    out_of_balance += row[ib].get<double>() >= 0.02;
  }
  EXPECT_EQ(pushed, 5);
  EXPECT_EQ(out_of_balance, ld["holds_out_of_balance"].get<int>());
  EXPECT_GT(s.r.summary["K_max"].get<double>(), 0);
}

TEST(Summary, TheAveragedKMaxIsTheSeriesPeakOverTheWindowAndTheOneKErrorJudges) {
  // the seed scene's default job (a body the tables measured, so K_error applies; two threads, no
  // frames: about 13 s): the summary's K_max_averaged is averaged_peak of its own series, no more
  // than the raw K_max, and K_error's K_max is that value (the benchmark's K_max), not the raw one
  json job = api::default_job("earth_pressure");
  job["numerics"]["threads"] = 2;
  job["output"] = {{"frames_at", json::array()}, {"frame_every", 0.0}};
  api::RunOptions opt;
  opt.out_dir = out_dir("averaged");
  const api::RunResult r = api::run_job(job, opt);
  ASSERT_EQ(r.status, api::RunResult::Status::kSucceeded) << r.error;
  std::string text;
  api::read_file(opt.out_dir + "/series.json", &text);
  fs::remove_all(opt.out_dir);
  LoadingRun c{r, json::parse(text, nullptr, false)};
  const std::size_t iu = c.col("u_over_h"), iK = c.col("K");
  std::vector<double> u, K;
  for (const auto& row : c.series["rows"]) u.push_back(row[iu]), K.push_back(row[iK]);
  const auto [kavg, at] = api::averaged_peak(u, K);
  ASSERT_TRUE(std::isfinite(kavg)) << "the push is longer than the window";
  const json& sum = r.summary;
  EXPECT_DOUBLE_EQ(sum["K_max_averaged"].get<double>(), kavg);
  EXPECT_DOUBLE_EQ(sum["u_over_h_at_K_max_averaged"].get<double>(), at);
  EXPECT_LT(kavg, sum["K_max"].get<double>());  // its raw peak is a spike of the first steps
  ASSERT_TRUE(sum["K_error"].value("applies", false)) << sum["K_error"].dump();
  EXPECT_DOUBLE_EQ(sum["K_error"]["K_max"]["value"].get<double>(), kavg);
  EXPECT_DOUBLE_EQ(sum["K_error"]["K_residual"]["value"].get<double>(), sum["K_residual"].get<double>());
}

TEST(Loading, AdaptiveSlowsToItsFloorWhenTheBodyNeverBalances) {
  // a target no body meets: the speed falls to min_speed and stays there
  LoadingRun a = run("adaptive_floor", {{"mode", "adaptive"}, {"unbalanced", 1e-9}, {"min_speed", 0.25}});
  ASSERT_EQ(a.r.status, api::RunResult::Status::kSucceeded) << a.r.error;
  const json& ld = a.r.summary["loading"];
  EXPECT_EQ(ld["mode"], "adaptive");
  const double ratio = ld["mean_speed_ratio"];
  EXPECT_GE(ratio, 0.25 - 1e-12);
  EXPECT_LT(ratio, 0.35);  // only the first chunks ran faster
  const double v_mean = ld["mean_wall_velocity_m_s"];
  EXPECT_LT(v_mean, 0.2 * 0.4);
  EXPECT_GT(v_mean, 0.2 * 0.25 * 0.5);  // the start ramp is slower still
}

TEST(Loading, AdaptiveAtFullSpeedIsTheConstantLoadingToTheBit) {
  // a target every state meets: the factor stays 1, so the wall moves exactly as at constant
  // speed and the run is the same to the bit
  LoadingRun c = run("constant", {{"mode", "constant"}});
  LoadingRun a = run("adaptive_full", {{"mode", "adaptive"}, {"unbalanced", 1.0}});
  ASSERT_EQ(c.r.status, api::RunResult::Status::kSucceeded) << c.r.error;
  ASSERT_EQ(a.r.status, api::RunResult::Status::kSucceeded) << a.r.error;
  ASSERT_DOUBLE_EQ(a.r.summary["loading"]["mean_speed_ratio"].get<double>(), 1.0);
  EXPECT_EQ(a.r.summary["K_max"].get<double>(), c.r.summary["K_max"].get<double>());
  EXPECT_EQ(a.r.summary["steps"], c.r.summary["steps"]);
  EXPECT_EQ(c.r.summary["loading"]["mode"], "constant");
}

TEST(Loading, BadSettingsAreNamed) {
  auto errs = api::validate_job(small_job({{"mode", "sometimes"}}));
  ASSERT_FALSE(errs.empty());
  EXPECT_EQ(errs[0].pointer, "/params/loading/mode");
  errs = api::validate_job(small_job({{"mode", "stepwise"}, {"step", 0}}));
  ASSERT_FALSE(errs.empty());
  EXPECT_EQ(errs[0].pointer, "/params/loading/step");
  errs = api::validate_job(small_job({{"mode", "adaptive"}, {"min_speed", 1.5}}));
  ASSERT_FALSE(errs.empty());
  EXPECT_EQ(errs[0].pointer, "/params/loading/min_speed");
}

}  // namespace

namespace {

// The settling (params.settle_*): its stages, the gravity's release and a resume inside it.
json settling_job(double release) {
  json j = small_job({{"mode", "constant"}});
  j["params"]["u_over_h_end"] = 0.001;
  j["params"]["settle_gravity_factor"] = 30.0;
  j["params"]["settle_release_time"] = release;
  j["output"] = {{"frames_at", json::array()}, {"frame_every", 0.0}};
  return j;
}

const json* stage(const json& settle, const std::string& name) {
  for (const json& s : settle["stages"])
    if (s["stage"] == name) return &s;
  return nullptr;
}

TEST(Settling, ReleaseTakesGravityDownBeforeTheEquilibriumIsJudged) {
  const double T = 0.05;
  for (bool trim : {false, true}) {
    json job = settling_job(T);
    job["params"]["trim_to_height"] = trim;
    api::RunOptions opt;
    opt.out_dir = out_dir("release");
    api::RunResult r = api::run_job(api::normalize_job(job), opt);
    fs::remove_all(opt.out_dir);
    ASSERT_EQ(r.status, api::RunResult::Status::kSucceeded) << r.error;
    const json& st = r.summary["settle"];
    EXPECT_TRUE(st["reached_equilibrium"].get<bool>()) << trim;
    const json* dep = stage(st, "deposition");
    const json* eq = stage(st, trim ? "equilibrium before the trim" : "equilibrium");
    ASSERT_TRUE(dep && eq) << st.dump();
    // the deposition ends first; the equilibrium is judged only once gravity is back at 1 g
    EXPECT_LT((*dep)["steps"].get<int64_t>(), (*eq)["steps"].get<int64_t>());
    EXPECT_GE((*eq)["time_s"].get<double>() - (*dep)["time_s"].get<double>(), T);
    const json& last = st["stages"].back();
    EXPECT_EQ(last["steps"], st["steps"]);
    if (trim) {  // this body stands above h: it is trimmed and settles again, at 1 g, later on
      EXPECT_GT(st["grains_removed_above_h"].get<int>(), 0);
      EXPECT_EQ(last["stage"], "equilibrium after the trim");
      EXPECT_GT(last["time_s"].get<double>(), (*eq)["time_s"].get<double>());
    }
  }
}

TEST(Settling, ARunResumedDuringTheReleaseSettlesTheSamePacking) {
  // a run cancelled while the release lasts (at a progress event: 4 a second of wall time),
  // resumed, must settle the packing of the run that never stopped. The release is made longer
  // (to the schema's largest, 1 s) until an event comes while it lasts: a faster engine crosses
  // a short one between two events.
  std::atomic<bool> cancel{false};
  api::RunCallbacks cb;
  double t_dep = 0, release = 0, cancelled_at = -1;
  cb.on_progress = [&](const json& e) {
    const double t = e["time_s"];
    if (e["phase"] == "settle" && t > t_dep && t < t_dep + 0.8 * release && !cancel) {
      cancelled_at = t;
      cancel = true;
    }
  };
  api::RunOptions ob;
  ob.out_dir = out_dir("release_resumed");
  ob.cancel = &cancel;
  bool inside = false;
  json job;
  api::RunResult ra;
  for (double r : {0.5, 1.0}) {
    if (inside) break;
    release = r;
    job = api::normalize_job(settling_job(release));
    api::RunOptions oa;
    oa.out_dir = out_dir("release_full");
    ra = api::run_job(job, oa);
    fs::remove_all(oa.out_dir);
    ASSERT_EQ(ra.status, api::RunResult::Status::kSucceeded) << ra.error;
    t_dep = (*stage(ra.summary["settle"], "deposition"))["time_s"];
    for (int attempt = 0; attempt < 3 && !inside; ++attempt) {
      fs::remove_all(ob.out_dir);
      cancel = false;
      cancelled_at = -1;
      api::RunResult rb = api::run_job(job, ob, cb);
      ASSERT_NE(rb.status, api::RunResult::Status::kFailed) << rb.error;
      inside = rb.status == api::RunResult::Status::kCancelled && cancelled_at > 0 &&
               fs::exists(ob.out_dir + "/checkpoint.bin");
    }
  }
  ASSERT_TRUE(inside) << "no progress event came during a release of 0.5 or 1 s (3 tries each)";
  cancel = false;
  ob.resume = true;
  api::RunResult rc = api::run_job(job, ob);
  fs::remove_all(ob.out_dir);
  ASSERT_EQ(rc.status, api::RunResult::Status::kSucceeded) << rc.error;
  EXPECT_TRUE(rc.summary["resumed"].get<bool>());
  EXPECT_EQ(ra.summary["settle"], rc.summary["settle"]);
  EXPECT_EQ(ra.summary["K_max"], rc.summary["K_max"]);
}

}  // namespace
