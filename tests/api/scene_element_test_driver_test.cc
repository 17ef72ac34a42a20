// The element-test scenes (triaxial, biaxial: api/scene_element_test_driver.cc) on small
// assemblies, end to end through run_job: the servo holds sigma_3, the friction angle of a
// frictionless assembly is near zero and of a rough dense one well above, bad settings end with
// a clear error (validation, a compaction that cannot end, a cell that cannot take its grains).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>

#include "api/file_io.h"
#include "api/job_runner.h"
#include "api/job_schema.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json small_job(const std::string& scene, const json& params, const json& numerics = json::object()) {
  json p = {{"count", scene == "triaxial" ? 200 : 250}, {"axial_strain_end", 0.04}};
  p.update(params);
  json n = {{"threads", 1}};
  n.update(numerics);
  return {{"scene", scene}, {"params", p}, {"numerics", n},
          {"output", {{"frames_at", json::array()}, {"frame_every", 0.0}, {"series_every", 5e-4}}}};
}

struct SceneRun {
  api::RunResult r;
  json series;
  std::vector<double> col(const std::string& name) const {
    const auto& c = series["columns"];
    std::size_t k = 0;
    while (k < c.size() && c[k] != name) ++k;
    std::vector<double> v;
    if (k < c.size())
      for (const auto& row : series["rows"]) v.push_back(row[k]);
    return v;
  }
};

SceneRun run(const std::string& name, const json& job) {
  SceneRun out;
  api::RunOptions opt;
  opt.out_dir = (fs::temp_directory_path() / ("demd_elem_" + name + "_" + std::to_string(::getpid()))).string();
  fs::remove_all(opt.out_dir);
  out.r = api::run_job(job, opt);
  std::string text;
  api::read_file(opt.out_dir + "/series.json", &text);
  out.series = json::parse(text, nullptr, false);
  fs::remove_all(opt.out_dir);
  return out;
}

// The servo's promise: every wall within params.stress_tolerance (2%) of sigma_3 at the end of
// the compaction, and the lateral walls within 5% through the shear (after the first 0.5% of
// axial strain, while the lateral walls take up the start of the axial load)
void expect_servo_holds(const SceneRun& s, int lateral_axes) {
  ASSERT_EQ(s.r.status, api::RunResult::Status::kSucceeded) << s.r.error;
  const json& b = s.r.summary["element_test"];
  EXPECT_LT(b["compaction"]["stress_error"].get<double>(), 0.02);
  const auto e1 = s.col("axial_strain"), s3 = s.col("sigma_3"), s2 = s.col("sigma_2");
  ASSERT_GT(e1.size(), 50u);
  int checked = 0;
  for (std::size_t k = 0; k < e1.size(); ++k) {
    if (e1[k] < 0.005) continue;
    EXPECT_NEAR(s3[k], 1e5, 5e3) << "axial strain " << e1[k];
    if (lateral_axes == 2) {
      EXPECT_NEAR(s2[k], 1e5, 5e3) << "axial strain " << e1[k];
    }
    ++checked;
  }
  EXPECT_GT(checked, 50);
  EXPECT_GE(e1.back(), 0.04);
}

TEST(ElementTestScene, TriaxialServoHoldsAndRoughDenseSampleIsStrong) {
  // the default material (mu = 18 deg, rolling resistance), compacted frictionless: dense
  SceneRun s = run("tri_rough", small_job("triaxial", json::object()));
  expect_servo_holds(s, 2);
  const json& b = s.r.summary["element_test"];
  EXPECT_GT(b["phi_peak_deg"].get<double>(), 25);
  EXPECT_GT(b["dilatancy_deg_at_peak"].get<double>(), 0);  // a dense sample dilates
  EXPECT_GT(b["e_end"].get<double>(), b["e0"].get<double>());
  // the series' own columns agree with one another: q = sigma_1 - the mean lateral stress,
  // p the mean stress, stress_ratio = q / p
  const auto s1 = s.col("sigma_1"), s2 = s.col("sigma_2"), s3 = s.col("sigma_3");
  const auto p = s.col("p"), q = s.col("q"), eta = s.col("stress_ratio");
  for (std::size_t k = 0; k < s1.size(); k += 10) {
    EXPECT_NEAR(p[k], (s1[k] + s2[k] + s3[k]) / 3, 1e-6 * p[k]);
    EXPECT_NEAR(q[k], s1[k] - 0.5 * (s2[k] + s3[k]), 1e-6 * std::abs(p[k]));
    EXPECT_NEAR(eta[k], q[k] / p[k], 1e-9);
  }
  const auto I = s.col("inertial_number");
  EXPECT_LT(I.back(), 1e-3);  // quasi-static
  // compacted frictionless: grain-grain contacts per grain well above a loose packing's (the
  // isostatic 6 of frictionless spheres counts the walls' contacts too, which a cell of 200
  // grains has many of, and no rattlers); the shear's dilation opens contacts
  const auto z = s.col("coordination");
  EXPECT_GT(z.front(), 3.0);
  EXPECT_LT(z.back(), z.front());
}

TEST(ElementTestScene, FrameAtAxialStrainZeroIsTheCompactedSample) {
  // output.frames_at [0]: a frame of the compacted sample at the shear's start, with the
  // spheres' z, and the summary's six wall positions around it (an export to another code)
  json job = small_job("triaxial", {{"axial_strain_end", 0.002}});
  job["output"]["frames_at"] = {0.0};
  api::RunOptions opt;
  opt.out_dir = (fs::temp_directory_path() / ("demd_elem_frame0_" + std::to_string(::getpid()))).string();
  fs::remove_all(opt.out_dir);
  api::RunResult r = api::run_job(job, opt);
  ASSERT_EQ(r.status, api::RunResult::Status::kSucceeded) << r.error;
  auto read = [&](const std::string& path) {
    std::string text;
    api::read_file(opt.out_dir + path, &text);
    return json::parse(text, nullptr, false);
  };
  const json index = read("/frames/index.json"), p = read("/frames/000000/particles.json");
  fs::remove_all(opt.out_dir);
  const json& c = r.summary["element_test"]["compaction"];
  ASSERT_TRUE(index.is_array() && !index.empty());
  EXPECT_EQ(index[0]["u_over_h"].get<double>(), 0.0);  // its position: the axial strain
  EXPECT_EQ(index[0]["step"], c["steps"]);               // the last step of the compaction
  ASSERT_TRUE(p.is_object() && p.contains("z"));
  ASSERT_EQ(p["z"].size(), 200u);
  const std::vector<double> w = c["walls_m"].get<std::vector<double>>();
  ASSERT_EQ(w.size(), 6u);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(w[2 * a + 1] - w[2 * a], c["cell_m"][a].get<double>(), 1e-12) << a;
  // every centre inside the walls, within one radius of overlap (the walls press the grains)
  const char* axis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    for (std::size_t k = 0; k < 200; ++k) {
      const double x = p[axis[a]][k], rad = p["r"][k];
      EXPECT_GT(x, w[2 * a] + 0.5 * rad) << axis[a] << " " << k;
      EXPECT_LT(x, w[2 * a + 1] - 0.5 * rad) << axis[a] << " " << k;
    }
}

TEST(ElementTestScene, FrictionlessAssembliesHaveAlmostNoStrength) {
  // mu = 0, no contact moments: the strength is the geometric one of a frictionless packing,
  // small: below 12 deg at the peak here (frictionless spheres reach about 6 deg in the critical
  // state, Peyneau & Roux 2008, Phys. Rev. E 78; the peak of 200-250 grains between walls
  // comes out at 9-11 deg), against the 25+ deg of the rough assemblies above
  for (const char* scene : {"triaxial", "biaxial"}) {
    SceneRun s = run(std::string("smooth_") + scene,
                small_job(scene, {{"material", {{"friction_deg", 0.0}}}}, {{"rolling", false}}));
    ASSERT_EQ(s.r.status, api::RunResult::Status::kSucceeded) << scene << ": " << s.r.error;
    const double phi = s.r.summary["element_test"]["phi_peak_deg"];
    EXPECT_LT(phi, 12) << scene;
    EXPECT_GE(phi, 0) << scene;
  }
}

TEST(ElementTestScene, BiaxialServoHoldsAndLayerIsStrong) {
  SceneRun s = run("bi_rough", small_job("biaxial", json::object()));
  expect_servo_holds(s, 1);
  const json& b = s.r.summary["element_test"];
  EXPECT_GT(b["phi_peak_deg"].get<double>(), 25);
  const double phi = b["phi_peak_deg"].get<double>() * 3.14159265358979323846 / 180;
  EXPECT_NEAR(b["K_p_rankine"]["phi_peak"].get<double>(), (1 + std::sin(phi)) / (1 - std::sin(phi)), 1e-9);
  EXPECT_EQ(b["compaction"]["walls_m"].size(), 4u);  // the layer's four walls
  // the layer: no out-of-plane stress; p and q of its two principal stresses
  const auto s1 = s.col("sigma_1"), s2 = s.col("sigma_2"), s3 = s.col("sigma_3"), p = s.col("p");
  EXPECT_EQ(s2.back(), 0.0);
  EXPECT_NEAR(p.back(), 0.5 * (s1.back() + s3.back()), 1e-6 * p.back());
}

TEST(ElementTestScene, BadSettingsAreRefusedWithTheirFields) {
  auto pointers = [](const json& job) {
    std::vector<std::string> v;
    for (const auto& e : api::validate_job(job)) v.push_back(e.pointer);
    return v;
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(pointers({{"scene", "triaxial"}, {"params", {{"sigma_3", -1}}}}), V{"/params/sigma_3"});
  EXPECT_EQ(pointers({{"scene", "triaxial"}, {"params", {{"strain_rate", 0}}}}), V{"/params/strain_rate"});
  EXPECT_EQ(pointers({{"scene", "biaxial"}, {"params", {{"axial_strain_end", 0.9}}}}),
            V{"/params/axial_strain_end"});
  EXPECT_EQ(pointers({{"scene", "biaxial"}, {"params", {{"servo_gain", 2}}}}), V{"/params/servo_gain"});
  EXPECT_EQ(pointers({{"scene", "triaxial"}, {"params", {{"height", 0.2}}}}), V{"/params/height"});
  EXPECT_TRUE(api::validate_job(api::default_job("triaxial")).empty());
  EXPECT_TRUE(api::validate_job(api::default_job("biaxial")).empty());
  const auto errs = api::validate_job({{"scene", "uniaxial"}});
  ASSERT_EQ(errs.size(), 1u);
  EXPECT_NE(errs[0].message.find("\"triaxial\" \"biaxial\""), std::string::npos) << errs[0].message;
}

TEST(ElementTestScene, ImpossibleCompactionAndOverfullCellEndWithAnError) {
  // the compaction cannot reach its stress and equilibrium in 1 ms
  SceneRun s = run("cap", small_job("triaxial", {{"compaction_max_time", 0.001}}));
  EXPECT_EQ(s.r.status, api::RunResult::Status::kFailed);
  EXPECT_NE(s.r.error.find("compaction did not reach sigma_3"), std::string::npos) << s.r.error;
  // grains at a solid fraction no random sequential addition reaches
  SceneRun f = run("fit", small_job("biaxial", {{"initial_fraction", 0.85}}));
  EXPECT_EQ(f.r.status, api::RunResult::Status::kFailed);
  EXPECT_NE(f.r.error.find("cannot take"), std::string::npos) << f.r.error;
}

TEST(ElementTestScene, ServoThatCannotFollowTheShearStopsTheJob) {
  // lateral walls capped at 0.05 1/s against an axial rate of 5 1/s: the lateral stress runs away
  SceneRun s = run("hold", small_job("biaxial", {{"strain_rate", 5.0}, {"servo_max_rate", 0.05},
                                            {"axial_strain_end", 0.1}}));
  EXPECT_EQ(s.r.status, api::RunResult::Status::kFailed);
  EXPECT_NE(s.r.error.find("cannot hold its stress"), std::string::npos) << s.r.error;
}

// The element tests list their pairs with a skin of 0.1 mean radius where the job leaves it to
// the engine (numerics.skin 0), for speed; a thicker skin (the engine's 0.3 mean radius, about
// 0.75 mm at d50 = 5 mm) lists more pairs and must give the same test to the bit: every pair in
// contact is listed at either
TEST(ElementTestScene, TheSkinChangesNoResult) {
  for (const char* scene : {"triaxial", "biaxial"}) {
    SceneRun thin = run(std::string("skin_thin_") + scene, small_job(scene, json::object()));
    SceneRun thick = run(std::string("skin_thick_") + scene,
                         small_job(scene, json::object(), {{"skin", 0.00075}}));
    ASSERT_EQ(thin.r.status, api::RunResult::Status::kSucceeded) << thin.r.error;
    ASSERT_EQ(thick.r.status, api::RunResult::Status::kSucceeded) << thick.r.error;
    // the skins did differ: 0.1 of the mean radius (about 0.25 mm at d50 = 5 mm) and the job's
    const double thin_skin = thin.r.summary["element_test"]["compaction"]["skin_m"];
    EXPECT_GT(thin_skin, 0.1 * 0.25 * 0.005) << scene;  // above 0.1 of the smallest radius
    EXPECT_LT(thin_skin, 0.1 * 0.75 * 0.005) << scene;  // below 0.1 of the largest
    EXPECT_EQ(thick.r.summary["element_test"]["compaction"]["skin_m"].get<double>(), 0.00075)
        << scene;
    for (const char* k :
         {"phi_peak_deg", "phi_residual_deg", "dilatancy_deg_at_peak", "e0", "e_end"})
      EXPECT_EQ(thin.r.summary["element_test"][k], thick.r.summary["element_test"][k])
          << scene << " " << k;
    const json& a = thin.series["rows"];
    const json& b = thick.series["rows"];
    ASSERT_EQ(a.size(), b.size()) << scene;
    ASSERT_GT(a.size(), 50u) << scene;
    for (std::size_t r = 0; r < a.size(); ++r)  // all but the last column, the wall time
      for (std::size_t c = 0; c + 1 < a[r].size(); ++c)
        ASSERT_EQ(a[r][c], b[r][c]) << scene << " " << r << "," << c;
  }
}

// A run cancelled in the shear and resumed from its checkpoint ends as the uninterrupted run: the
// scene's checkpointed state (the shear's reference height and volume, e0, the hold monitor) and
// the engine's bring back every sample to the bit.
TEST(ElementTestScene, ResumedShearMatchesTheUninterruptedRun) {
  // a shear of several progress intervals (250 ms), so that an event comes in its middle: to
  // 4% axial strain it took about 0.2 s here, and the cancel often came after its end
  const json job = small_job("triaxial", {{"axial_strain_end", 0.12}});
  api::RunOptions oa;
  oa.out_dir = (fs::temp_directory_path() / ("demd_elem_full_" + std::to_string(::getpid()))).string();
  fs::remove_all(oa.out_dir);
  const api::RunResult ra = api::run_job(job, oa);
  ASSERT_EQ(ra.status, api::RunResult::Status::kSucceeded) << ra.error;
  std::atomic<bool> cancel{false};
  api::RunOptions ob;
  ob.out_dir = (fs::temp_directory_path() / ("demd_elem_resumed_" + std::to_string(::getpid()))).string();
  ob.cancel = &cancel;
  api::RunCallbacks cb;
  cb.on_progress = [&](const json& p) {
    if (p["phase"] == "shear" && p.value("axial_strain", 0.0) > 0.002) cancel = true;
  };
  bool mid_shear = false;  // (on a loaded machine the event may come after the last step)
  for (int attempt = 0; attempt < 5 && !mid_shear; ++attempt) {
    fs::remove_all(ob.out_dir);
    cancel = false;
    const api::RunResult rb = api::run_job(job, ob, cb);
    ASSERT_NE(rb.status, api::RunResult::Status::kFailed) << rb.error;
    mid_shear = rb.status == api::RunResult::Status::kCancelled &&
                fs::exists(ob.out_dir + "/checkpoint.bin");
  }
  ASSERT_TRUE(mid_shear) << "in five tries the cancel never came before the shear ended";
  cancel = false;
  ob.resume = true;
  const api::RunResult rc = api::run_job(job, ob);
  ASSERT_EQ(rc.status, api::RunResult::Status::kSucceeded) << rc.error;
  EXPECT_TRUE(rc.summary["resumed"].get<bool>());
  for (const char* k : {"phi_peak_deg", "phi_residual_deg", "dilatancy_deg_at_peak", "e0", "e_end"})
    EXPECT_EQ(ra.summary["element_test"][k], rc.summary["element_test"][k]) << k;
  auto rows = [](const std::string& dir) {
    std::string text;
    api::read_file(dir + "/series.json", &text);
    return json::parse(text)["rows"];
  };
  const json sa = rows(oa.out_dir), sb = rows(ob.out_dir);
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t r = 0; r < sa.size(); ++r)  // all but the last column, the wall time
    for (std::size_t c = 0; c + 1 < sa[r].size(); ++c) ASSERT_EQ(sa[r][c], sb[r][c]) << r << "," << c;
  fs::remove_all(oa.out_dir);
  fs::remove_all(ob.out_dir);
}

}  // namespace
