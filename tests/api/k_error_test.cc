// The error bar of a job's K (api/k_error.h): the wall speed's bias against the quasi-static
// limit from the published tables, the packing scatter, the interval's formula, and no error
// claimed for a setting the tables do not cover.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "api/accuracy_tables.h"
#include "api/csv_table.h"
#include "api/job_schema.h"
#include "api/k_error.h"

namespace {

using nlohmann::json;

json job_with(const json& params, const json& numerics = json::object()) {
  json j = {{"scene", "earth_pressure"}, {"params", params}, {"numerics", numerics}};
  return api::normalize_job(j);
}

// The tables' joint-limit rows of `metric` at d50 = 5 mm, read here on their own: K0, a, p per packing.
struct Fit {
  double K0, a, p;
};
std::vector<Fit> fits(const std::string& metric) {
  std::vector<Fit> out;
  for (const auto& r : api::csv_rows(api::kAccuracyLimitCsv))
    if (r.at("metric") == metric && r.at("form") == "joint" && r.at("body") == "5mm" && r.at("seed") != "scatter" &&
        r.at("limit_determined") == "yes")
      out.push_back({std::stod(r.at("K0")), std::stod(r.at("coef_a")), std::stod(r.at("exponent_p"))});
  return out;
}

TEST(KError, AFittedWallSpeedGetsTheMedianBiasOfThePackingsAndItsInterval) {
  const double v = 0.025;  // a rung of the ladder, no preset's speed
  const json e = api::k_error(job_with({{"wall_velocity", v}}), 10.0, 6.0);
  ASSERT_TRUE(e["applies"].get<bool>()) << e.dump();
  EXPECT_EQ(e["bias_from"], "the fitted K(v)");
  for (const char* metric : {"K_max", "K_residual"}) {
    std::vector<double> b;
    for (const Fit& f : fits(metric)) b.push_back(f.a * std::pow(v, f.p) / f.K0);
    ASSERT_EQ(b.size(), 3u);
    std::sort(b.begin(), b.end());
    const json& m = e[metric];
    EXPECT_NEAR(m["bias_pct"].get<double>(), 100 * b[1], 0.051) << metric;
    EXPECT_NEAR(m["bias_pct_range"][0].get<double>(), 100 * b[0], 0.051);
    EXPECT_NEAR(m["bias_pct_range"][1].get<double>(), 100 * b[2], 0.051);
    // x / (1 + b), and the interval 1.96 relative uncertainties either side of it
    const double x = m["value"], qs = m["quasi_static"];
    EXPECT_NEAR(qs, x / (1 + b[1]), 1e-9 * x);
    const double s = m["packing_scatter_pct"].get<double>() / 100;
    const double u_b = 0.5 * (b[2] - b[0]) / (1 + b[1]);
    const double u = std::sqrt(s * s + u_b * u_b);
    EXPECT_NEAR(m["relative_uncertainty_pct"].get<double>(), 100 * u, 0.15);  // s is rounded
    EXPECT_NEAR(m["interval_95"][0].get<double>(), qs * (1 - 1.96 * u), 0.01 * qs);
    EXPECT_NEAR(m["interval_95"][1].get<double>(), qs * (1 + 1.96 * u), 0.01 * qs);
  }
}

TEST(KError, TheBiasGrowsWithTheWallSpeedAndIsMeasuredAtAPreset) {
  auto bias = [](double v) {
    return api::k_error(job_with({{"wall_velocity", v}}), 10, 6)["K_max"]["bias_pct"].get<double>();
  };
  EXPECT_LT(bias(0.003125), bias(0.00625));
  EXPECT_LT(bias(0.00625), bias(0.025));
  // the default preset's wall (0.05 m/s): its own runs against each packing's K0, as GET /scenes
  // states them
  const json d = api::k_error(job_with(json::object()), 10, 6);
  EXPECT_NE(d["bias_from"].get<std::string>().find("default preset"), std::string::npos);
  const json lim = api::accuracy_preset("default").error["against_limit"];
  EXPECT_NEAR(d["K_max"]["bias_pct"].get<double>(), lim["K_max_pct"].get<double>(), 0.11);
  EXPECT_NEAR(d["K_residual"]["bias_pct"].get<double>(), lim["K_residual_pct"].get<double>(), 0.11);
  // above the fitted range and no preset there: extrapolated, and said so
  const json x = api::k_error(job_with({{"wall_velocity", 0.2}}), 10, 6);
  EXPECT_NE(x["bias_from"].get<std::string>().find("extrapolated"), std::string::npos);
}

TEST(KError, TheAccuratePresetsDashpotHasItsOwnMeasuredBias) {
  // the accurate preset (a contact dashpot, no local damping, the reference's wall): its own
  // runs against each packing's K0, not the reference's, though both push at 0.0125 m/s
  const json acc = api::k_error(job_with(json::object(), {{"preset", "accurate"}}), 10, 6);
  ASSERT_TRUE(acc["applies"].get<bool>()) << acc.dump();
  EXPECT_NE(acc["bias_from"].get<std::string>().find("accurate preset"), std::string::npos) << acc.dump();
  const json lim = api::accuracy_preset("accurate").error["against_limit"];
  EXPECT_NEAR(acc["K_residual"]["bias_pct"].get<double>(), lim["K_residual_pct"].get<double>(), 0.11);
  const json ref = api::k_error(job_with(json::object(), {{"preset", "reference"}}), 10, 6);
  EXPECT_NE(ref["bias_from"].get<std::string>().find("reference preset"), std::string::npos);
  EXPECT_NE(acc["K_residual"]["bias_pct"], ref["K_residual"]["bias_pct"]);
  // the dashpot at another wall speed: measured at the preset's speed only
  const json other = api::k_error(job_with({{"wall_velocity", 0.05}}, {{"preset", "accurate"}}), 10, 6);
  EXPECT_FALSE(other["applies"].get<bool>()) << other.dump();
}

TEST(KError, NoErrorIsClaimedForASettingTheTablesDoNotCover) {
  const json e = api::k_error(job_with({{"preset", "d50_2mm"}}), 10, 6);
  EXPECT_FALSE(e["applies"].get<bool>());
  const std::string why = e["why"];
  EXPECT_NE(why.find("/params/d50"), std::string::npos) << why;
  EXPECT_NE(why.find("/params/count"), std::string::npos) << why;
  EXPECT_FALSE(e.contains("K_max"));
  EXPECT_FALSE(api::k_error(job_with({{"loading", {{"mode", "adaptive"}}}}), 10, 6)["applies"].get<bool>());
  EXPECT_FALSE(api::k_error(job_with({{"material", {{"beta", 0.5}}}}), 10, 6)["applies"].get<bool>());
  EXPECT_FALSE(api::k_error(job_with(json::object(), {{"dt_safety", 1.5}}), 10, 6)["applies"].get<bool>());
  // another damping: its drag changes the bias (docs/performance.md, "Local damping and the wall
  // speed"), so the paper's alpha's table does not cover it
  const json d = api::k_error(job_with(json::object(), {{"damping", 0.3}}), 10, 6);
  EXPECT_FALSE(d["applies"].get<bool>());
  EXPECT_NE(d["why"].get<std::string>().find("/numerics/damping"), std::string::npos) << d.dump();
  // what the tables vary or ignore keeps the error: seed, threads, output, the time step up to 1
  EXPECT_TRUE(api::k_error(job_with({{"seed", 7}}, {{"threads", 2}, {"dt_safety", 0.5}}), 10, 6)["applies"].get<bool>());
  // a scene other than earth_pressure
  EXPECT_FALSE(api::k_error(api::default_job("box_settle"), 1, 1)["applies"].get<bool>());
}

TEST(KError, AMissingResidualHasNoValueAndNoInterval) {
  const json e = api::k_error(job_with(json::object()), 10, std::nan(""));
  ASSERT_TRUE(e["applies"].get<bool>());
  EXPECT_TRUE(e["K_residual"]["value"].is_null());
  EXPECT_FALSE(e["K_residual"].contains("interval_95"));
  EXPECT_TRUE(e["K_max"].contains("interval_95"));
  EXPECT_EQ(e["K_max"]["value"], 10.0);
}

}  // namespace
