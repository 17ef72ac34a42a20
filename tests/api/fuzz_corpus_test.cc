// fuzz_corpus_test.cc: replays every input of fuzz/corpus (the libFuzzer harness's seeds and
// findings, fuzz/job_fuzzer.cc) through the job intake, and checks what validation must reject
// before a job runs (docs/stability.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "api/job_schema.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_all(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

bool all_finite(const json& j) {
  if (j.is_number_float()) return std::isfinite(j.get<double>());
  if (j.is_structured())
    for (const auto& e : j) if (!all_finite(e)) return false;
  return true;
}

TEST(FuzzCorpus, EveryInputIsHandledAndValidOutputsRevalidate) {
  const fs::path dir = fs::path(DEMD_SOURCE_DIR) / "fuzz" / "corpus";
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int files = 0, parsed = 0, valid = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    ++files;
    SCOPED_TRACE(e.path().filename().string());
    const std::string body = read_all(e.path());
    json job = json::parse(body, nullptr, false);
    if (job.is_discarded()) continue;
    ++parsed;
    if (job.is_object()) job.erase("priority");
    std::vector<api::FieldError> errs;
    ASSERT_NO_THROW(errs = api::validate_job(job));
    for (const auto& fe : errs) {
      EXPECT_TRUE(fe.pointer.empty() || fe.pointer[0] == '/') << fe.pointer;
      EXPECT_FALSE(fe.message.empty()) << fe.pointer;
    }
    if (!errs.empty()) continue;
    ++valid;
    json n;
    ASSERT_NO_THROW(n = api::normalize_job(job));
    EXPECT_TRUE(all_finite(n));
    EXPECT_NO_THROW(api::check_limits(n, api::JobLimits{}));
    std::vector<api::FieldError> again;
    ASSERT_NO_THROW(again = api::validate_job(n));
    EXPECT_TRUE(again.empty()) << again[0].pointer << ": " << again[0].message;
    EXPECT_EQ(api::normalize_job(n), n);
  }
  EXPECT_GE(files, 10);
  EXPECT_GT(parsed, 0);
  EXPECT_GT(valid, 0);
}

// The first problem at `pointer`, or "" when there is none.
std::string problem_at(const json& job, const std::string& pointer) {
  for (const auto& e : api::validate_job(job))
    if (e.pointer == pointer) return e.message;
  return "";
}

TEST(ValidationRejects, TimeStepAboveTheStableEstimate) {
  json job = {{"scene", "box_settle"}, {"numerics", {{"dt", 1e-3}}}};
  const std::string msg = problem_at(job, "/numerics/dt");
  EXPECT_NE(msg.find("stable estimate"), std::string::npos) << msg;
  // just below the estimate (r_min / sqrt(E_c / rho)) is accepted
  const double est = 0.0005 / std::sqrt(0.3e9 / 2600.0);
  job["numerics"]["dt"] = 0.99 * est;
  EXPECT_EQ(problem_at(job, "/numerics/dt"), "");
  job["numerics"]["dt"] = 1.01 * est;
  EXPECT_NE(problem_at(job, "/numerics/dt"), "");
  json ep = {{"scene", "earth_pressure"}, {"numerics", {{"dt", 1e-4}}}};
  EXPECT_NE(problem_at(ep, "/numerics/dt").find("stable estimate"), std::string::npos);
}

TEST(ValidationRejects, GrainsLargerThanTheBox) {
  json job = {{"scene", "box_settle"}, {"params", {{"r_max", 0.01}, {"box", {0.015, 0.1, 0.05}}}}};
  EXPECT_NE(problem_at(job, "/params/box/0").find("2 r_max"), std::string::npos);
  job["params"]["box"] = {0.05, 0.015, 0.05};
  EXPECT_NE(problem_at(job, "/params/box/1"), "");
  job["params"]["box"] = {0.05, 0.05, 0.015};  // planar: z is not a constraint
  EXPECT_EQ(problem_at(job, "/params/box/2"), "");
  job["params"]["planar"] = false;
  EXPECT_NE(problem_at(job, "/params/box/2"), "");
  json ep = {{"scene", "earth_pressure"}, {"params", {{"d50", 0.05}, {"height", 0.2}}}};
  EXPECT_NE(problem_at(ep, "/params/height").find("10 d50"), std::string::npos);
}

TEST(ValidationRejects, BoxWithTheWrongNumberOfElements) {
  // the cross-field check reads box[0..2]: a box of another length is an error of its own first
  for (json box : {json::array({0.05}), json::array(), json::array({0.05, 0.1, 0.05, 0.1})}) {
    json job = {{"scene", "box_settle"}, {"params", {{"box", box}}}};
    EXPECT_NE(problem_at(job, "/params/box").find("3 elements"), std::string::npos) << box.dump();
  }
}

TEST(ValidationRejects, ZeroOrNegativeStiffnessWithTheRange) {
  for (double e : {0.0, -1.0, -1e9}) {
    for (const char* scene : {"box_settle", "earth_pressure"}) {
      json job = {{"scene", scene}, {"params", {{"material", {{"E_c", e}}}}}};
      const std::string msg = problem_at(job, "/params/material/E_c");
      EXPECT_NE(msg.find("(0, 1e+13] Pa"), std::string::npos) << scene << " " << e << ": " << msg;
    }
  }
  json job = {{"scene", "box_settle"}, {"params", {{"material", {{"nu_c", 0}, {"density", -1}}}}}};
  EXPECT_NE(problem_at(job, "/params/material/nu_c"), "");
  EXPECT_NE(problem_at(job, "/params/material/density"), "");
}

TEST(ValidationRejects, NonFiniteAndHugeNumbers) {
  // JSON has no NaN literal; the largest doubles must still be range-checked
  for (double v : {1e308, -1e308, std::numeric_limits<double>::max()}) {
    json job = {{"scene", "box_settle"}, {"params", {{"duration", v}, {"r_min", v}}}, {"numerics", {{"dt", v}}}};
    EXPECT_NE(problem_at(job, "/params/duration"), "");
    EXPECT_NE(problem_at(job, "/params/r_min"), "");
    EXPECT_NE(problem_at(job, "/numerics/dt"), "");
  }
  json nan_job = {{"scene", "box_settle"}, {"params", {{"duration", std::nan("")}}}};  // a NaN built in C++
  EXPECT_NE(problem_at(nan_job, "/params/duration"), "");
  json big = {{"scene", "box_settle"}, {"params", {{"count", 18446744073709551615ull}}}};
  EXPECT_NE(problem_at(big, "/params/count"), "");
}

TEST(ValidationRejects, UnknownMemberNamesAreEscapedPointers) {
  json job = {{"scene", "box_settle"}, {"params", {{"a/b~c", 1}}}};
  EXPECT_EQ(problem_at(job, "/params/a~1b~0c"), "unknown field");
}

TEST(Limits, GrainsAndStepsFailWithTheField) {
  const json n = api::normalize_job({{"scene", "box_settle"}, {"params", {{"count", 500}, {"duration", 10}}}});
  api::JobLimits lim;
  lim.max_particles = 100;
  lim.max_steps = 1000;
  auto errs = api::check_limits(n, lim);
  ASSERT_EQ(errs.size(), 2u);
  EXPECT_EQ(errs[0].pointer, "/params/count");
  EXPECT_NE(errs[0].message.find("limit of 100 grains"), std::string::npos);
  EXPECT_EQ(errs[1].pointer, "/params/duration");
  EXPECT_NE(errs[1].message.find("limit is 1000 steps"), std::string::npos) << errs[1].message;
  EXPECT_TRUE(api::check_limits(n, api::JobLimits{}).empty());
  const json ep = api::normalize_job({{"scene", "earth_pressure"}});
  EXPECT_TRUE(api::check_limits(ep, api::JobLimits{}).empty());
  EXPECT_EQ(api::check_limits(ep, lim).back().pointer, "/params/u_over_h_end");
}

}  // namespace
