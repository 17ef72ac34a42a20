// The study's statistics (server/study_aggregate.h) on synthetic members with a known mean and
// spread, and its exports (server/study_export.h) read back.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>

#include "api/hdf5_io.h"
#include "server/study_aggregate.h"
#include "server/study_export.h"
#include "tests/common/temp_dir.h"

using nlohmann::json;
using namespace server::study;

namespace {

// The sample standard deviation of {m - a, m - b, m + b, m + a}: sqrt((2a^2 + 2b^2) / 3).
double sd4(double a, double b) { return std::sqrt((2 * a * a + 2 * b * b) / 3); }

MemberData member(int index, const std::string& state, double v, int seed, json summary,
                  std::optional<Curve> curve = std::nullopt) {
  MemberData m;
  m.index = index;
  m.job_id = "job" + std::to_string(index);
  m.state = state;
  m.varied = {{"/params/wall_velocity", v}, {"/params/seed", seed}};
  m.summary = std::move(summary);
  m.curve = std::move(curve);
  return m;
}

}  // namespace

// Student's t: the published two-sided 95% points (e.g. NIST/SEMATECH e-Handbook, table 1.3.6.7.2)
TEST(StudyAggregate, StudentTQuantiles) {
  EXPECT_NEAR(t975(1), 12.706, 1e-3);
  EXPECT_NEAR(t975(2), 4.303, 1e-3);
  EXPECT_NEAR(t975(3), 3.182, 1e-3);
  EXPECT_NEAR(t975(5), 2.571, 1e-3);
  EXPECT_NEAR(t975(10), 2.228, 1e-3);
  EXPECT_NEAR(t975(30), 2.042, 1e-3);
  EXPECT_NEAR(t975(100), 1.984, 1e-3);
  EXPECT_NEAR(t975(999), 1.962, 1e-3);
  // dof 2 in closed form: P(|T| < t) = t / sqrt(t^2 + 2) = 0.95
  EXPECT_NEAR(t975(2), std::sqrt(2 * 0.95 * 0.95 / (1 - 0.95 * 0.95)), 1e-10);
  EXPECT_TRUE(std::isnan(t975(0)));
}

TEST(StudyAggregate, DescribeKnownSample) {
  // mean 3, sd sqrt(2.5), interval 3 -/+ t975(4) sqrt(2.5) / sqrt(5)
  const Stats s = describe({1, 2, 3, 4, 5});
  EXPECT_EQ(s.n, 5u);
  EXPECT_DOUBLE_EQ(*s.mean, 3.0);
  EXPECT_NEAR(*s.sd, std::sqrt(2.5), 1e-14);
  const double half = 2.7764451052 * std::sqrt(2.5) / std::sqrt(5.0);
  EXPECT_NEAR(*s.ci_lo, 3 - half, 1e-8);
  EXPECT_NEAR(*s.ci_hi, 3 + half, 1e-8);
  // one value: a mean, no spread and no interval (null in JSON, never NaN)
  const json one = to_json(describe({7.5}));
  EXPECT_EQ(one["n"], 1);
  EXPECT_EQ(one["mean"], 7.5);
  EXPECT_TRUE(one["sd"].is_null());
  EXPECT_TRUE(one["ci95_lo"].is_null());
  EXPECT_TRUE(one["ci95_hi"].is_null());
  const json none = to_json(describe({}));
  EXPECT_EQ(none["n"], 0);
  EXPECT_TRUE(none["mean"].is_null());
}

TEST(StudyAggregate, FlattenTakesNumbersWithDottedNames) {
  const json s = {{"K_max", 2.5}, {"resumed", false}, {"mode", "x"}, {"list", {1, 2}},
                  {"K_residual", nullptr}, {"loading", {{"push_time_s", 3.0}, {"deep", {{"n", 4}}}}}};
  const auto f = flatten_numbers(s);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0], (std::pair<std::string, double>("K_max", 2.5)));
  EXPECT_EQ(f[1], (std::pair<std::string, double>("loading.deep.n", 4)));
  EXPECT_EQ(f[2], (std::pair<std::string, double>("loading.push_time_s", 3.0)));
  EXPECT_EQ(summary_unit("K_max"), "-");
  EXPECT_EQ(summary_unit("loading.push_time_s"), "s");
  EXPECT_EQ(summary_unit("loading.mean_wall_velocity_m_s"), "m/s");
  EXPECT_EQ(summary_unit("settle.height_m"), "m");
  EXPECT_EQ(summary_unit("timing_s.push"), "s");
  EXPECT_EQ(summary_unit("something_else"), "");
}

TEST(StudyAggregate, MonotoneCurveAndInterpolation) {
  // settling rows at u/h = 0 (the last one kept), a row that steps back (left out)
  const Curve c = monotone_curve({0, 0, 0, 0.1, 0.05, 0.2}, {9, 8, 1, 2, 100, 4});
  ASSERT_EQ(c.x, (std::vector<double>{0, 0.1, 0.2}));
  EXPECT_EQ(c.y, (std::vector<double>{1, 2, 4}));
  EXPECT_DOUBLE_EQ(interpolate(c, 0.05), 1.5);
  EXPECT_DOUBLE_EQ(interpolate(c, 0.15), 3.0);
  EXPECT_DOUBLE_EQ(interpolate(c, -1), 1.0);
  EXPECT_DOUBLE_EQ(interpolate(c, 1), 4.0);
}

// Curves K = c_k u/h on different grids and ranges: on the common range their mean is
// mean(c) u/h and their spread sd(c) u/h, exactly (linear interpolation of a line).
TEST(StudyAggregate, CurvesOnTheCommonRange) {
  const std::vector<double> c = {1.0, 2.0, 4.0, 5.0};  // mean 3, sd sqrt(10/3)
  std::vector<Curve> curves;
  for (size_t k = 0; k < c.size(); ++k) {
    Curve cu;
    const double end = 0.1 + 0.01 * static_cast<double>(k), step = 0.003 + 0.001 * static_cast<double>(k);
    for (double u = 0.001 * static_cast<double>(k); u < end + 1e-12; u += step) {
      cu.x.push_back(u);
      cu.y.push_back(c[k] * u);
    }
    curves.push_back(cu);
  }
  const CurveStats s = aggregate_curves(curves, 11);
  ASSERT_EQ(s.x.size(), 11u);
  EXPECT_EQ(s.n, 4u);
  // the range all cover: from the latest start (0.003) to the earliest end (the first curve's last u)
  EXPECT_DOUBLE_EQ(s.x.front(), 0.003);
  EXPECT_DOUBLE_EQ(s.x.back(), curves[0].x.back());
  for (size_t i = 0; i < s.x.size(); ++i) {
    const double u = s.x[i];
    EXPECT_NEAR(*s.at[i].mean, 3 * u, 1e-12);
    EXPECT_NEAR(*s.at[i].sd, sd4(2, 1) * u, 1e-12);
    const double half = t975(3) * sd4(2, 1) * u / 2;
    EXPECT_NEAR(*s.at[i].ci_lo, 3 * u - half, 1e-12);
    EXPECT_NEAR(*s.at[i].ci_hi, 3 * u + half, 1e-12);
  }
  // no common range, or a curve of one point: nothing
  Curve late{{0.5, 0.6}, {1, 1}};
  EXPECT_TRUE(aggregate_curves({curves[0], late}, 11).x.empty());
  EXPECT_TRUE(aggregate_curves({Curve{{0.0}, {1.0}}}, 11).x.empty());
  EXPECT_TRUE(to_json(aggregate_curves({}, 11)).is_null());
}

// Two wall speeds x four seeds, one member failed: each group's mean, spread and interval of
// K_max, a nested value and the K curve are the synthetic ones.
TEST(StudyAggregate, ReplicaGroupsOfASyntheticStudy) {
  const std::vector<std::string> varied = {"/params/wall_velocity", "/params/seed"};
  std::vector<MemberData> ms;
  // K_max = m -/+ a, m -/+ b per group: group 0.1 m = 10, (a, b) = (2, 1); group 0.2 m = 20, (4, 3)
  const double dev[2][4] = {{-2, -1, 1, 2}, {-4, -3, 3, 4}};
  for (int g = 0; g < 2; ++g) {
    const double v = 0.1 * (g + 1), m = 10.0 * (g + 1);
    for (int s = 0; s < 4; ++s) {
      const int idx = g * 4 + s;
      const double kmax = m + dev[g][s];
      Curve cu{{0, 0.01, 0.02}, {0, kmax * 0.01, kmax * 0.02}};
      ms.push_back(member(idx, "succeeded", v, s + 1,
                          {{"K_max", kmax}, {"loading", {{"push_time_s", 2.0 * (g + 1)}}}}, cu));
    }
  }
  // a fifth member of group 0.1 that failed: not counted
  ms.push_back(member(8, "failed", 0.1, 5, {{"K_max", 1000.0}}));
  const json a = aggregate(varied, "/params/seed", ms, 3);
  EXPECT_EQ(a["replica_pointer"], "/params/seed");
  EXPECT_EQ(a["confidence"], 0.95);
  ASSERT_EQ(a["groups"].size(), 2u) << a.dump(1);
  for (int g = 0; g < 2; ++g) {
    const json& gr = a["groups"][g];
    const double m = 10.0 * (g + 1), sd = g == 0 ? sd4(2, 1) : sd4(4, 3);
    EXPECT_EQ(gr["varied"], json({{"/params/wall_velocity", 0.1 * (g + 1)}}));
    EXPECT_EQ(gr["succeeded"], 4);
    EXPECT_EQ(gr["members"].size(), g == 0 ? 5u : 4u);
    const json& k = gr["values"]["K_max"];
    EXPECT_EQ(k["n"], 4);
    EXPECT_NEAR(k["mean"].get<double>(), m, 1e-12);
    EXPECT_NEAR(k["sd"].get<double>(), sd, 1e-12);
    EXPECT_NEAR(k["ci95_lo"].get<double>(), m - t975(3) * sd / 2, 1e-12);
    EXPECT_NEAR(k["ci95_hi"].get<double>(), m + t975(3) * sd / 2, 1e-12);
    // a value equal in every replica: no spread
    EXPECT_NEAR(gr["values"]["loading.push_time_s"]["mean"].get<double>(), 2.0 * (g + 1), 1e-12);
    EXPECT_EQ(gr["values"]["loading.push_time_s"]["sd"].get<double>(), 0.0);
    const json& cu = gr["K_curve"];
    ASSERT_TRUE(cu.is_object());
    EXPECT_EQ(cu["n"], 4);
    EXPECT_EQ(cu["u_over_h"], json({0.0, 0.01, 0.02}));
    EXPECT_NEAR(cu["mean"][2].get<double>(), m * 0.02, 1e-12);
    EXPECT_NEAR(cu["sd"][1].get<double>(), sd * 0.01, 1e-12);
  }
  // without replicas every member is its own group of one: means, and null spreads
  const json single = aggregate({"/params/wall_velocity"}, "", {ms[0]}, 3);
  EXPECT_TRUE(single["replica_pointer"].is_null());
  EXPECT_TRUE(single["groups"][0]["values"]["K_max"]["sd"].is_null());
  EXPECT_TRUE(single["groups"][0]["K_curve"]["sd"][0].is_null());
}

// The error bar of a group's mean K: mean / (1 + b), and the replicas' interval combined with the
// bias's uncertainty (study_aggregate.h); none for a setting without a measured error.
TEST(StudyAggregate, TheGroupsMeanKCarriesItsErrorBar) {
  const json ke = {{"applies", true},
                   {"K_max", {{"bias_pct", 50.0}, {"bias_pct_range", {40.0, 60.0}}, {"limit_uncertainty_pct", 5.0}}},
                   {"K_residual", {{"bias_pct", 20.0}, {"bias_pct_range", {20.0, 20.0}}}}};
  std::vector<MemberData> ms;
  const double kmax[3] = {10, 12, 14};
  for (int s = 0; s < 3; ++s)
    ms.push_back(member(s, "succeeded", 0.05, s + 1, {{"K_max", kmax[s]}, {"K_residual", 6.0}, {"K_error", ke}}));
  const json g = aggregate({"/params/wall_velocity", "/params/seed"}, "/params/seed", ms, 3)["groups"][0];
  const json& e = g["K_error"]["K_max"];
  ASSERT_TRUE(e.is_object()) << g.dump(1);
  EXPECT_EQ(e["n"], 3);
  const double qs = 12.0 / 1.5;                               // mean 12, b = 0.5
  EXPECT_NEAR(e["quasi_static_mean"].get<double>(), qs, 1e-12);
  const double w = t975(2) * 2.0 / std::sqrt(3.0) / 1.5;      // sd 2, n 3
  const double u_b = 0.5 * 0.2 / 1.5;                         // biases 40-60%
  const double u_0 = 0.05;                                    // the limit known to 5%
  const double half = std::sqrt(w * w + std::pow(1.96 * qs, 2) * (u_b * u_b + u_0 * u_0));
  EXPECT_NEAR(e["interval_95"][0].get<double>(), qs - half, 1e-9);
  EXPECT_NEAR(e["interval_95"][1].get<double>(), qs + half, 1e-9);
  // equal residuals, one bias and no limit uncertainty stated: an interval of zero width around 6 / 1.2
  const json& r = g["K_error"]["K_residual"];
  EXPECT_NEAR(r["quasi_static_mean"].get<double>(), 5.0, 1e-12);
  EXPECT_NEAR(r["interval_95"][1].get<double>() - r["interval_95"][0].get<double>(), 0.0, 1e-12);
  // one replica: an estimate, no interval
  const json one = aggregate({"/params/seed"}, "/params/seed", {ms[0]}, 3)["groups"][0]["K_error"]["K_max"];
  EXPECT_NEAR(one["quasi_static_mean"].get<double>(), 10.0 / 1.5, 1e-12);
  EXPECT_TRUE(one["interval_95"].is_null());
  EXPECT_EQ(e["of"], "K_max");  // these summaries have no averaged K_max
  // members with the benchmark's K_max (K_max_averaged): the error bar is that one's mean's
  std::vector<MemberData> avg = ms;
  const double kavg[3] = {8, 9, 10};
  for (int s = 0; s < 3; ++s) avg[s].summary["K_max_averaged"] = kavg[s];
  const json ea = aggregate({"/params/seed"}, "/params/seed", avg, 3)["groups"][0]["K_error"]["K_max"];
  EXPECT_EQ(ea["of"], "K_max_averaged");
  EXPECT_NEAR(ea["quasi_static_mean"].get<double>(), 9.0 / 1.5, 1e-12);
  // a setting with no measured error: null
  for (auto& m : ms) m.summary["K_error"] = {{"applies", false}, {"why", "differs"}};
  EXPECT_TRUE(aggregate({"/params/seed"}, "/params/seed", ms, 3)["groups"][0]["K_error"].is_null());
}

TEST(StudyAggregate, TableColumnsAndExports) {
  const std::vector<std::string> varied = {"/params/wall_velocity", "/params/seed"};
  std::vector<MemberData> ms = {
      member(0, "succeeded", 0.1, 1, {{"wall_s", 2.0}, {"K_max", 3.5}, {"e0", 0.25}}),
      member(1, "running", 0.2, 1, nullptr)};
  ms[1].varied["/params/wall_velocity"] = "fast, \"very\"";  // a text cell that needs quoting
  const Table t = build_table(varied, {{"/params/wall_velocity", "m/s"}}, ms);
  std::vector<std::string> names;
  for (const auto& c : t.columns) names.push_back(c.name);
  // the leading summary columns first, then the rest in key order
  EXPECT_EQ(names, (std::vector<std::string>{"member", "job_id", "state", "/params/wall_velocity",
                                             "/params/seed", "K_max", "e0", "wall_s"}));
  EXPECT_EQ(t.columns[3].unit, "m/s");
  EXPECT_EQ(t.columns[5].unit, "-");
  EXPECT_EQ(t.columns[7].unit, "s");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0][5], 3.5);
  EXPECT_TRUE(t.rows[1][5].is_null());
  const json tj = t.to_json();
  EXPECT_EQ(tj["columns"][4]["unit"], nullptr);
  EXPECT_EQ(tj["rows"][1][2], "running");

  const std::string csv = table_csv(t);
  EXPECT_EQ(csv.substr(0, csv.find("\r\n")),
            "member,job_id,state,/params/wall_velocity [m/s],/params/seed,K_max [-],e0 [-],wall_s [s]");
  EXPECT_NE(csv.find("\r\n0,job0,succeeded,0.1,1,3.5,0.25,2.0\r\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\r\n1,job1,running,\"fast, \"\"very\"\"\",1,,,\r\n"), std::string::npos) << csv;

  // the HDF5 image, written to a file and read back
  const std::string image = table_h5(t, "abc", "speeds");
  const auto dir = demd_test::make_temp_dir("table_h5");
  const std::string path = (dir / "t.h5").string();
  std::ofstream(path, std::ios::binary) << image;
  namespace h5 = api::h5;
  h5::H5Lock lock;
  h5::Hid f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open");
  EXPECT_EQ(h5::read_string_attr(f, "format"), "demd-study-table");
  EXPECT_EQ(h5::read_string_attr(f, "study_id"), "abc");
  h5::Hid g(H5Gopen2(f, "table", H5P_DEFAULT), H5Gclose, "table");
  EXPECT_EQ(h5::list_links(g, true),
            (std::vector<std::string>{"member", "job_id", "state", "params.wall_velocity",
                                      "params.seed", "K_max", "e0", "wall_s"}));
  const auto k = h5::read_vector<double>(g, "K_max", 2);
  EXPECT_EQ(k[0], 3.5);
  EXPECT_TRUE(std::isnan(k[1]));
  h5::Hid ds(H5Dopen2(g, "params.seed", H5P_DEFAULT), H5Dclose, "seed");
  EXPECT_EQ(h5::read_string_attr(ds, "name"), "/params/seed");
  h5::Hid ds2(H5Dopen2(g, "wall_s", H5P_DEFAULT), H5Dclose, "wall_s");
  EXPECT_EQ(h5::read_string_attr(ds2, "units"), "s");
  // a text column: fixed-length strings
  h5::Hid st(H5Dopen2(g, "state", H5P_DEFAULT), H5Dclose, "state");
  h5::Hid type(H5Dget_type(st), H5Tclose, "type");
  const size_t len = H5Tget_size(type);
  std::string buf(len * 2, '\0');
  ASSERT_GE(H5Dread(st, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), 0);
  auto text = [&](size_t i) {  // null-padded to the longest, "succeeded"
    const std::string s = buf.substr(i * len, len);
    return s.substr(0, s.find('\0'));
  };
  EXPECT_EQ(len, 9u);
  EXPECT_EQ(text(0), "succeeded");
  EXPECT_EQ(text(1), "running");
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}
