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

// The tables' joint-limit rows of `metric` of `body` (5mm, 2mm), read here on their own: K0, a, p
// per packing.
struct Fit {
  double K0, a, p, K0_unc;
};
std::vector<Fit> fits(const std::string& metric, const std::string& body = "5mm") {
  std::vector<Fit> out;
  for (const auto& r : api::csv_rows(api::kAccuracyLimitCsv))
    if (r.at("metric") == metric && r.at("form") == "joint" && r.at("body") == body && r.at("seed") != "scatter" &&
        r.at("limit_determined") == "yes")
      out.push_back({std::stod(r.at("K0")), std::stod(r.at("coef_a")), std::stod(r.at("exponent_p")),
                     std::stod(r.at("K0_unc"))});
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// the median relative uncertainty of the packings' K0
double limit_uncertainty(const std::vector<Fit>& fs) {
  std::vector<double> u;
  for (const Fit& f : fs) u.push_back(f.K0_unc / f.K0);
  return median(u);
}

TEST(KError, AFittedWallSpeedGetsTheMedianBiasOfThePackingsAndItsInterval) {
  const double v = 0.025;  // a rung of the ladder, no preset's speed
  const json e = api::k_error(job_with({{"wall_velocity", v}}), 10.0, 6.0);
  ASSERT_TRUE(e.at("applies").get<bool>()) << e.dump();
  EXPECT_EQ(e.at("bias_from"), "the fitted K(v)");
  for (const char* metric : {"K_max", "K_residual"}) {
    std::vector<double> b;
    for (const Fit& f : fits(metric)) b.push_back(f.a * std::pow(v, f.p) / f.K0);
    ASSERT_EQ(b.size(), 3u);
    std::sort(b.begin(), b.end());
    const json& m = e[metric];
    EXPECT_NEAR(m.at("bias_pct").get<double>(), 100 * b[1], 0.051) << metric;
    EXPECT_NEAR(m.at("bias_pct_range")[0].get<double>(), 100 * b[0], 0.051);
    EXPECT_NEAR(m.at("bias_pct_range")[1].get<double>(), 100 * b[2], 0.051);
    // x / (1 + b), and the interval 1.96 relative uncertainties either side of it
    const double x = m.at("value"), qs = m.at("quasi_static");
    EXPECT_NEAR(qs, x / (1 + b[1]), 1e-9 * x);
    const double s = m.at("packing_scatter_pct").get<double>() / 100;
    const double u_b = 0.5 * (b[2] - b[0]) / (1 + b[1]);
    const double u_0 = limit_uncertainty(fits(metric));
    EXPECT_NEAR(m.at("limit_uncertainty_pct").get<double>(), 100 * u_0, 0.051) << metric;
    EXPECT_GT(u_0, 0.01);  // K0 is known to a few per cent, not exactly
    const double u = std::sqrt(s * s + u_b * u_b + u_0 * u_0);
    EXPECT_NEAR(m.at("relative_uncertainty_pct").get<double>(), 100 * u, 0.15);  // s is rounded
    EXPECT_NEAR(m.at("interval_95")[0].get<double>(), qs * (1 - 1.96 * u), 0.01 * qs);
    EXPECT_NEAR(m.at("interval_95")[1].get<double>(), qs * (1 + 1.96 * u), 0.01 * qs);
  }
}

TEST(KError, TheBiasGrowsWithTheWallSpeedAndIsMeasuredAtAPreset) {
  auto bias = [](double v) {
    return api::k_error(job_with({{"wall_velocity", v}}), 10, 6).at("K_max").at("bias_pct").get<double>();
  };
  EXPECT_LT(bias(0.003125), bias(0.00625));
  EXPECT_LT(bias(0.00625), bias(0.025));
  // the default preset's wall (0.05 m/s): its own runs against each packing's K0, as GET /scenes
  // states them
  const json d = api::k_error(job_with(json::object()), 10, 6);
  EXPECT_NE(d.at("bias_from").get<std::string>().find("default preset"), std::string::npos);
  const json lim = api::accuracy_preset("default").error.at("against_limit");
  EXPECT_NEAR(d.at("K_max").at("bias_pct").get<double>(), lim.at("K_max_pct").get<double>(), 0.11);
  EXPECT_NEAR(d.at("K_residual").at("bias_pct").get<double>(), lim.at("K_residual_pct").get<double>(), 0.11);
  // above the fitted range and no preset there: extrapolated, and said so
  const json x = api::k_error(job_with({{"wall_velocity", 0.2}}), 10, 6);
  EXPECT_NE(x.at("bias_from").get<std::string>().find("extrapolated"), std::string::npos);
}

TEST(KError, TheAccuratePresetsDashpotHasItsOwnMeasuredBias) {
  // the accurate preset (a contact dashpot, no local damping, the reference's wall): its own
  // runs against each packing's K0, not the reference's, though both push at 0.0125 m/s
  const json acc = api::k_error(job_with(json::object(), {{"preset", "accurate"}}), 10, 6);
  ASSERT_TRUE(acc.at("applies").get<bool>()) << acc.dump();
  EXPECT_NE(acc.at("bias_from").get<std::string>().find("accurate preset"), std::string::npos) << acc.dump();
  const json lim = api::accuracy_preset("accurate").error.at("against_limit");
  EXPECT_NEAR(acc.at("K_residual").at("bias_pct").get<double>(), lim.at("K_residual_pct").get<double>(), 0.11);
  const json ref = api::k_error(job_with(json::object(), {{"preset", "reference"}}), 10, 6);
  EXPECT_NE(ref.at("bias_from").get<std::string>().find("reference preset"), std::string::npos);
  EXPECT_NE(acc.at("K_residual").at("bias_pct"), ref.at("K_residual").at("bias_pct"));
  // the dashpot at another wall speed: measured at the preset's speed only
  const json other = api::k_error(job_with({{"wall_velocity", 0.05}}, {{"preset", "accurate"}}), 10, 6);
  EXPECT_FALSE(other.at("applies").get<bool>()) << other.dump();
}

TEST(KError, NoErrorIsClaimedForASettingTheTablesDoNotCover) {
  const json e = api::k_error(job_with({{"preset", "d50_1mm"}}), 10, 6);
  EXPECT_FALSE(e.at("applies").get<bool>());
  const std::string why = e.at("why");
  EXPECT_NE(why.find("/params/d50"), std::string::npos) << why;
  EXPECT_NE(why.find("/params/count"), std::string::npos) << why;
  EXPECT_FALSE(e.contains("K_max"));
  EXPECT_FALSE(api::k_error(job_with({{"loading", {{"mode", "adaptive"}}}}), 10, 6).at("applies").get<bool>());
  EXPECT_FALSE(api::k_error(job_with({{"material", {{"beta", 0.5}}}}), 10, 6).at("applies").get<bool>());
  EXPECT_FALSE(api::k_error(job_with(json::object(), {{"dt_safety", 1.5}}), 10, 6).at("applies").get<bool>());
  // another damping: its drag changes the bias (docs/performance.md, "Local damping and the wall
  // speed"), so the paper's alpha's table does not cover it
  const json d = api::k_error(job_with(json::object(), {{"damping", 0.3}}), 10, 6);
  EXPECT_FALSE(d.at("applies").get<bool>());
  EXPECT_NE(d.at("why").get<std::string>().find("/numerics/damping"), std::string::npos) << d.dump();
  // what the tables vary or ignore keeps the error: seed, threads, output, the time step up to 1
  EXPECT_TRUE(api::k_error(job_with({{"seed", 7}}, {{"threads", 2}, {"dt_safety", 0.5}}), 10, 6).at("applies").get<bool>());
  // a scene other than earth_pressure
  EXPECT_FALSE(api::k_error(api::default_job("box_settle"), 1, 1).at("applies").get<bool>());
}

TEST(KError, TheTwoMillimetreBodyIsItsOwnAndQuotesOnlyADeterminedLimit) {
  // the d50_2mm preset's job is judged by the 2 mm packings' rows, not the 5 mm ones: with their
  // limit determined, by their bias; without, no error is claimed, and the reason says so
  const json d = api::k_error(job_with({{"preset", "d50_2mm"}}), 10, 6);
  EXPECT_NE(d.at("basis").get<std::string>().find("d50 = 2 mm"), std::string::npos) << d.dump();
  const std::vector<Fit> two = fits("K_max", "2mm");
  if (two.empty()) {
    EXPECT_FALSE(d.at("applies").get<bool>()) << d.dump();
    EXPECT_NE(d.at("why").get<std::string>().find("no determined quasi-static limit"), std::string::npos) << d.dump();
    EXPECT_NE(d.at("why").get<std::string>().find("d50 = 2 mm"), std::string::npos) << d.dump();
    EXPECT_FALSE(d.contains("K_max"));
  } else {
    ASSERT_TRUE(d.at("applies").get<bool>()) << d.dump();
    EXPECT_DOUBLE_EQ(d.at("d50_m").get<double>(), 0.002);
    const json lim = api::accuracy_preset("default").error.at("at_d50_2mm").at("against_limit");
    EXPECT_NEAR(d.at("K_max").at("bias_pct").get<double>(), lim.at("K_max_pct").get<double>(), 0.11);
    // two packings whose K0 agree better than each is known: the interval keeps K0's uncertainty
    const double u_0 = d.at("K_max").at("limit_uncertainty_pct").get<double>();
    EXPECT_NEAR(u_0, 100 * limit_uncertainty(two), 0.051) << d.dump();
    EXPECT_GE(d.at("K_max").at("relative_uncertainty_pct").get<double>(), u_0 - 0.051) << d.dump();
    // a rung of the 2 mm ladder, no preset's speed: the 2 mm fit's bias
    const double v = 0.025;
    const json r = api::k_error(job_with({{"preset", "d50_2mm"}, {"wall_velocity", v}}), 10, 6);
    std::vector<double> b;
    for (const Fit& f : two) b.push_back(f.a * std::pow(v, f.p) / f.K0);
    EXPECT_NEAR(r.at("K_max").at("bias_pct").get<double>(), 100 * median(b), 0.051);
  }
  // the 2 mm body with another grain count is not measured; the error names that field only
  const json c = api::k_error(job_with({{"preset", "d50_2mm"}, {"count", 9000}}), 10, 6);
  EXPECT_FALSE(c.at("applies").get<bool>());
  EXPECT_NE(c.at("why").get<std::string>().find("/params/count"), std::string::npos) << c.dump();
  EXPECT_EQ(c.at("why").get<std::string>().find("/params/d50"), std::string::npos) << c.dump();
}

// The benchmark's K_max: the peak of K averaged over a window of u/h, only where the whole window
// lies inside the series.
TEST(KError, TheAveragedPeakSmoothsASpikeAndKeepsToTheSeries) {
  // a plateau of K = 2 sampled every 0.001 of u/h over 0-0.1, with a spike of one sample (K = 50)
  // at u/h = 0.004 and a broad bump of K = 4 over 0.050-0.060
  std::vector<double> u, K;
  for (int i = 0; i <= 100; ++i) {
    u.push_back(0.001 * i);
    K.push_back(i == 4 ? 50.0 : (i >= 50 && i <= 60) ? 4.0 : 2.0);
  }
  const auto [kavg, at] = api::averaged_peak(u, K, 0.005);
  // the window of 0.005 holds 5 samples (|u_j - u_i| <= 0.0025: i-2..i+2); the spike's
  // windows average (4 * 2 + 50) / 5 = 11.6, the bump's whole windows 4
  EXPECT_NEAR(kavg, 11.6, 1e-9);
  EXPECT_NEAR(at, 0.003, 1e-12);  // the first of the spike's windows that lies inside the series (u >= 0.0025)
  // without the spike the bump wins, at the first sample whose window lies inside it
  K[4] = 2.0;
  const auto [k2, at2] = api::averaged_peak(u, K, 0.005);
  EXPECT_NEAR(k2, 4.0, 1e-9);
  EXPECT_NEAR(at2, 0.052, 1e-12);
  // the brute force of the definition, over a ragged series
  std::vector<double> v = {0, 0.0007, 0.0011, 0.003, 0.0031, 0.0062, 0.0065, 0.009, 0.0121, 0.013};
  std::vector<double> k = {1, 3, 2, 7, 5, 4, 9, 1, 6, 2};
  double best = -1, best_u = -1;
  const double w = 0.004;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] < v.front() + w / 2 || v[i] > v.back() - w / 2) continue;
    double s = 0;
    int n = 0;
    for (std::size_t j = 0; j < v.size(); ++j)
      if (std::abs(v[j] - v[i]) <= w / 2 + 1e-12) s += k[j], ++n;
    if (s / n > best) best = s / n, best_u = v[i];
  }
  const auto [k3, at3] = api::averaged_peak(v, k, w);
  EXPECT_NEAR(k3, best, 1e-12);
  EXPECT_EQ(at3, best_u);
  // a series shorter than the window has no averaged peak
  const auto [k4, at4] = api::averaged_peak({0, 0.001, 0.002}, {1, 2, 3}, 0.005);
  EXPECT_TRUE(std::isnan(k4) && std::isnan(at4));
  EXPECT_TRUE(std::isnan(api::averaged_peak({0.1}, {1}).first));
}

TEST(KError, AMissingResidualHasNoValueAndNoInterval) {
  const json e = api::k_error(job_with(json::object()), 10, std::nan(""));
  ASSERT_TRUE(e.at("applies").get<bool>());
  EXPECT_TRUE(e.at("K_residual").at("value").is_null());
  EXPECT_FALSE(e.at("K_residual").contains("interval_95"));
  EXPECT_TRUE(e.at("K_max").contains("interval_95"));
  EXPECT_EQ(e.at("K_max").at("value"), 10.0);
}

}  // namespace
