// The earth-pressure scene's loadings (params.loading): constant, adaptive and stepwise, on a
// small body; what each promises of the wall and of the samples.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <cmath>
#include <fstream>
#include <sstream>

#include "api/job_runner.h"
#include "api/job_schema.h"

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
  std::ifstream f(opt.out_dir + "/series.json");
  std::stringstream ss;
  ss << f.rdbuf();
  out.series = json::parse(ss.str(), nullptr, false);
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
