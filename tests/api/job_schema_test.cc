// job_schema_test.cc: defaults, ranges and the error paths of job validation.
#include "api/job_schema.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace api {
namespace {

using nlohmann::json;

bool has_error(const std::vector<FieldError>& errs, const std::string& pointer) {
  for (auto& e : errs)
    if (e.pointer == pointer) return true;
  return false;
}

TEST(JobSchema, JsonSchemaStatesEveryFieldOfTheCatalog) {
  // job_json_schema() and the catalog come from the same table: each scene's branch has each
  // field at its pointer with the catalog's type, default, choices and bounds, and no other
  const json schema = job_json_schema();
  const json cat = scenes_catalog();
  ASSERT_EQ(schema["oneOf"].size(), cat["scenes"].size());
  EXPECT_EQ(cat["schema"], schema);
  for (std::size_t k = 0; k < cat["scenes"].size(); ++k) {
    const json& sc = cat["scenes"][k];
    const json& branch = schema["oneOf"][k];
    EXPECT_EQ(branch["properties"]["scene"]["const"], sc["name"]);
    std::size_t leaves = 0;
    for (const json& f : sc["fields"]) {
      const std::string ptr = f["pointer"];
      std::string path;  // /params/d50 -> /properties/params/properties/d50
      for (std::size_t from = 1, to; from <= ptr.size(); from = to + 1) {
        to = ptr.find('/', from);
        if (to == std::string::npos) to = ptr.size();
        path += "/properties/" + ptr.substr(from, to - from);
      }
      ASSERT_TRUE(branch.contains(json::json_pointer(path))) << sc["name"] << " " << ptr;
      const json& p = branch.at(json::json_pointer(path));
      ++leaves;
      EXPECT_EQ(p["default"], f["default"]) << ptr;
      EXPECT_EQ(p["x-unit"], f["unit"]) << ptr;
      EXPECT_NE(p["description"].get<std::string>().find(f["range"].get<std::string>()), std::string::npos) << ptr;
      if (f.contains("enum")) {
        EXPECT_EQ(p["enum"], f["enum"]) << ptr;
      }
      if (f.contains("minimum")) {
        const json& b = f["type"] == "array" ? p["items"] : p;
        EXPECT_EQ(b[f["exclusive_minimum"].get<bool>() ? "exclusiveMinimum" : "minimum"], f["minimum"]) << ptr;
        if (f.contains("maximum")) {
          EXPECT_EQ(b[f["exclusive_maximum"].get<bool>() ? "exclusiveMaximum" : "maximum"], f["maximum"]) << ptr;
        }
      }
      // (a job's tags: the catalog's "tags", an array of strings in the schema)
      EXPECT_EQ(p["type"], f["type"] == "tags" ? json("array") : f["type"]) << ptr;
      if (f["type"] == "tags") {
        EXPECT_EQ(p["maxItems"], f["max_items"]) << ptr;
        EXPECT_EQ(p["items"]["maxLength"], f["max_length"]) << ptr;
      }
    }
    // no member the table lacks: count the schema's leaves (objects without "properties")
    std::size_t schema_leaves = 0;
    std::function<void(const json&)> walk = [&](const json& o) {
      for (auto& [name, sub] : o["properties"].items()) {
        if (name == "scene" && &o == &branch) continue;
        if (sub.contains("properties")) {
          EXPECT_EQ(sub["additionalProperties"], false) << name;
          walk(sub);
        } else {
          ++schema_leaves;
        }
      }
    };
    walk(branch);
    EXPECT_EQ(schema_leaves, leaves) << sc["name"];
    EXPECT_EQ(branch["additionalProperties"], false);
  }
}

TEST(JobSchema, DefaultJobIsValidAndHasThePapersValues) {
  const json j = default_job("earth_pressure");
  EXPECT_TRUE(validate_job(j).empty());
  EXPECT_DOUBLE_EQ(j["params"]["d50"], 0.005);
  EXPECT_EQ(j["params"]["count"], 2600);
  EXPECT_DOUBLE_EQ(j["params"]["material"]["E_c"], 0.3e9);
  EXPECT_DOUBLE_EQ(j["params"]["material"]["nu_c"], 0.3);
  EXPECT_DOUBLE_EQ(j["params"]["material"]["friction_deg"], 18);
  EXPECT_DOUBLE_EQ(j["params"]["material"]["beta"], 0.7);
  EXPECT_DOUBLE_EQ(j["params"]["material"]["eta"], 0.4);
  EXPECT_DOUBLE_EQ(j["numerics"]["damping"], 0.08);
  EXPECT_DOUBLE_EQ(j["params"]["u_over_h_end"], 0.15);
  EXPECT_EQ(j["params"]["mode"], "passive");
}

TEST(JobSchema, PresetsFillD50AndCountUnlessGiven) {
  json j = normalize_job({{"scene", "earth_pressure"}, {"params", {{"preset", "d50_1mm"}}}});
  EXPECT_DOUBLE_EQ(j["params"]["d50"], 0.001);
  EXPECT_EQ(j["params"]["count"], 62600);
  j = normalize_job({{"scene", "earth_pressure"}, {"params", {{"preset", "d50_2mm"}, {"count", 100}}}});
  EXPECT_EQ(j["params"]["count"], 100);
  EXPECT_DOUBLE_EQ(j["params"]["d50"], 0.002);
}

TEST(JobSchema, SettlingFieldsDefaultToTheStandardSettlingAndAreChecked) {
  // every grain-size preset keeps the standard settling (its errors were measured with it)
  for (const char* p : {"d50_5mm", "d50_2mm", "d50_1mm"}) {
    json j = normalize_job({{"scene", "earth_pressure"}, {"params", {{"preset", p}}}});
    EXPECT_DOUBLE_EQ(j["params"]["settle_gravity_factor"], 10.0) << p;
    EXPECT_DOUBLE_EQ(j["params"]["settle_release_time"], 0.0) << p;
    EXPECT_DOUBLE_EQ(j["params"]["generation_area_fraction"], 0.40) << p;
  }
  json j = normalize_job({{"scene", "earth_pressure"},
                          {"params", {{"preset", "d50_1mm"}, {"settle_release_time", 0.01}}}});
  EXPECT_DOUBLE_EQ(j["params"]["settle_release_time"], 0.01);
  EXPECT_EQ(j["params"]["count"], 62600);
  auto errs = validate_job({{"scene", "earth_pressure"}, {"params", {{"generation_area_fraction", 0.7}}}});
  ASSERT_FALSE(errs.empty());
  EXPECT_EQ(errs[0].pointer, "/params/generation_area_fraction");
  errs = validate_job({{"scene", "earth_pressure"}, {"params", {{"settle_release_time", -1}}}});
  ASSERT_FALSE(errs.empty());
  EXPECT_EQ(errs[0].pointer, "/params/settle_release_time");
}

TEST(JobSchema, AccuracyPresetsFillTheirSettingsUnlessGivenAndStateTheirError) {
  for (const AccuracyPreset& a : accuracy_presets()) {
    json j = normalize_job({{"scene", "earth_pressure"}, {"numerics", {{"preset", a.name}}}});
    EXPECT_DOUBLE_EQ(j["numerics"]["dt_safety"], a.dt_safety) << a.name;
    EXPECT_DOUBLE_EQ(j["params"]["wall_velocity"], a.wall_velocity) << a.name;
    EXPECT_DOUBLE_EQ(j["numerics"]["mass_scaling"], a.mass_scaling) << a.name;
    EXPECT_DOUBLE_EQ(j["numerics"]["damping"], a.damping) << a.name;
    EXPECT_DOUBLE_EQ(j["numerics"]["contact_damping"], a.contact_damping) << a.name;
    // what the job gives wins over the preset
    const json own = normalize_job({{"scene", "earth_pressure"},
                                    {"numerics", {{"preset", a.name}, {"damping", 0.1}, {"contact_damping", 0.2}}}});
    EXPECT_DOUBLE_EQ(own["numerics"]["damping"], 0.1) << a.name;
    EXPECT_DOUBLE_EQ(own["numerics"]["contact_damping"], 0.2) << a.name;
    j = normalize_job({{"scene", "earth_pressure"},
                       {"numerics", {{"preset", a.name}, {"dt_safety", 0.3}, {"mass_scaling", 2.0}}},
                       {"params", {{"wall_velocity", 0.07}}}});
    EXPECT_DOUBLE_EQ(j["numerics"]["dt_safety"], 0.3);
    EXPECT_DOUBLE_EQ(j["numerics"]["mass_scaling"], 2.0);
    EXPECT_DOUBLE_EQ(j["params"]["wall_velocity"], 0.07);
  }
  // GET /scenes states each preset's settings and its measured error, with the command
  const json cat = scenes_catalog();
  bool seen = false;
  for (const json& sc : cat["scenes"]) {
    if (sc["name"] != "earth_pressure") continue;
    seen = true;
    for (const AccuracyPreset& a : accuracy_presets()) {
      const json& e = sc["accuracy_presets"][a.name];
      EXPECT_DOUBLE_EQ(e["dt_safety"], a.dt_safety);
      EXPECT_TRUE(e["error"].contains("measured_by")) << e.dump();
      // the grain size the error was measured at: d50 = 5 mm, and 2 mm for the faster presets
      EXPECT_DOUBLE_EQ(e["error"].value("d50_m", 0.0), 0.005) << e.dump();
      EXPECT_DOUBLE_EQ(e["damping"], a.damping);
      EXPECT_DOUBLE_EQ(e["contact_damping"], a.contact_damping);
      // every preset's errors against each packing's quasi-static limit
      EXPECT_TRUE(e["error"]["against_limit"].contains("K_residual_pct_per_packing")) << a.name << e.dump();
      // and at d50 = 2 mm, on two packings: against their limit, and but for the reference
      // itself against the reference there
      ASSERT_TRUE(e["error"].contains("at_d50_2mm")) << e.dump();
      const json& f = e["error"].at("at_d50_2mm");
      EXPECT_DOUBLE_EQ(f.value("d50_m", 0.0), 0.002) << f.dump();
      EXPECT_EQ(f.value("seeds", 0), 2) << f.dump();
      // against the 2 mm limit where the table determines it (one error per packing)
      ASSERT_TRUE(f.contains("against_limit") && f.at("against_limit").is_object()) << a.name << f.dump();
      if (f.at("against_limit").contains("K_residual_pct_per_packing")) {
        EXPECT_EQ(f.at("against_limit").at("K_residual_pct_per_packing").size(), 2u) << a.name << f.dump();
      }
      EXPECT_TRUE(f.contains("push_s_1_thread") && f.at("push_s_1_thread").is_number()) << f.dump();
      if (a.name == "reference" || a.name == "accurate") continue;
      for (const char* k : {"K_max_pct", "K_max_pct_worst", "K_residual_pct", "K_residual_pct_worst",
                            "u_at_K_max", "incl_curved_deg", "push_s_1_thread"})
        EXPECT_TRUE(f.contains(k) && f.at(k).is_number()) << k << " " << f.dump();
      // a worst case is at least its median, and the zone counts only runs that found it
      EXPECT_GE(f.value("K_max_pct_worst", 0.0), f.value("K_max_pct", 1.0)) << f.dump();
      EXPECT_GE(f.value("K_residual_pct_worst", 0.0), f.value("K_residual_pct", 1.0)) << f.dump();
      EXPECT_GE(f.value("incl_curved_runs", 0), 1) << f.dump();
      EXPECT_LE(f.value("incl_curved_runs", 3), f.value("seeds", 0)) << f.dump();
    }
  }
  EXPECT_TRUE(seen);
  // box_settle takes only the time-step factor from a preset
  json b = normalize_job({{"scene", "box_settle"}, {"numerics", {{"preset", "fast"}}}});
  EXPECT_DOUBLE_EQ(b["numerics"]["mass_scaling"], 1.0);
}

TEST(JobSchema, TheContactDashpotIsForTheLayerOnly) {
  // default 0 (the paper's law); accepted in the layer's scenes, refused with its pointer in 3D
  EXPECT_DOUBLE_EQ(normalize_job({{"scene", "earth_pressure"}})["numerics"]["contact_damping"], 0.0);
  for (const char* scene : {"earth_pressure", "biaxial", "box_settle"})  // box_settle: planar by default
    EXPECT_TRUE(validate_job({{"scene", scene}, {"numerics", {{"contact_damping", 0.3}}}}).empty()) << scene;
  for (const json& job : {json{{"scene", "triaxial"}, {"numerics", {{"contact_damping", 0.3}}}},
                          json{{"scene", "box_settle"}, {"params", {{"planar", false}}},
                               {"numerics", {{"contact_damping", 0.3}}}},
                          json{{"scene", "earth_pressure"}, {"params", {{"layer", "walls"}}},
                               {"numerics", {{"contact_damping", 0.3}}}},
                          json{{"scene", "earth_pressure"}, {"numerics", {{"contact_damping", 1.0}}}}})
    EXPECT_TRUE(has_error(validate_job(job), "/numerics/contact_damping")) << job.dump();
  // the accurate preset's dashpot in the 3D layer: the preset is named, not a field never given
  EXPECT_TRUE(has_error(validate_job({{"scene", "earth_pressure"}, {"params", {{"layer", "walls"}}},
                                      {"numerics", {{"preset", "accurate"}}}}),
                        "/numerics/preset"));
  // the preset's two dampings go together: a job's own damping comes without the dashpot
  const json own = normalize_job({{"scene", "earth_pressure"},
                                  {"numerics", {{"preset", "accurate"}, {"damping", 0.05}}}});
  EXPECT_DOUBLE_EQ(own["numerics"]["damping"], 0.05);
  EXPECT_DOUBLE_EQ(own["numerics"]["contact_damping"], 0.0);
}

TEST(JobSchema, ErrorsNameTheFieldAndTheRange) {
  auto errs = validate_job({{"scene", "earth_pressure"}, {"params", {{"d50", -1}}}});
  ASSERT_EQ(errs.size(), 1u);
  EXPECT_EQ(errs[0].pointer, "/params/d50");
  EXPECT_NE(errs[0].message.find("m"), std::string::npos);
  EXPECT_NE(errs[0].message.find("["), std::string::npos) << errs[0].message;

  errs = validate_job({{"scene", "earth_pressure"},
                       {"params", {{"material", {{"E_c", 0}}}, {"mode", "sideways"}, {"count", 1.5}}},
                       {"numerics", {{"damping", 1.0}}}});
  EXPECT_TRUE(has_error(errs, "/params/material/E_c"));
  EXPECT_TRUE(has_error(errs, "/params/mode"));
  EXPECT_TRUE(has_error(errs, "/params/count"));
  EXPECT_TRUE(has_error(errs, "/numerics/damping"));
}

TEST(JobSchema, RejectsUnknownFieldsWrongTypesAndNonFinite) {
  auto errs = validate_job({{"scene", "earth_pressure"}, {"params", {{"d5O", 0.005}}}, {"extra", 1}});
  EXPECT_TRUE(has_error(errs, "/params/d5O"));
  EXPECT_TRUE(has_error(errs, "/extra"));
  errs = validate_job({{"scene", "earth_pressure"}, {"params", {{"d50", "5mm"}}}});
  EXPECT_TRUE(has_error(errs, "/params/d50"));
  errs = validate_job({{"scene", "earth_pressure"}, {"params", 7}});
  EXPECT_TRUE(has_error(errs, "/params"));
  errs = validate_job({{"scene", "earth_pressure"}, {"params", {{"wall_velocity", 1e308}}}});
  EXPECT_TRUE(has_error(errs, "/params/wall_velocity"));
  json nan_job = {{"scene", "earth_pressure"}, {"params", {{"d50", std::numeric_limits<double>::quiet_NaN()}}}};
  EXPECT_TRUE(has_error(validate_job(nan_job), "/params/d50"));
  EXPECT_TRUE(has_error(validate_job(json::array()), ""));
  EXPECT_TRUE(has_error(validate_job({{"scene", "nope"}}), "/scene"));
  EXPECT_TRUE(has_error(validate_job(json::object()), "/scene"));
}

TEST(JobSchema, ANameAndTagsAreCheckedAndKept) {
  const json ok = {{"scene", "box_settle"}, {"name", "loose sand, \u00e9t\u00e9 2"}, {"tags", json::array({"d50:5mm", "a_b.c-d"})}};
  EXPECT_TRUE(validate_job(ok).empty());
  const json n = normalize_job(ok);
  EXPECT_EQ(n["name"], ok["name"]);
  EXPECT_EQ(n["tags"], ok["tags"]);
  // left out: an empty name and no tags
  const json d = default_job("box_settle");
  EXPECT_EQ(d["name"], "");
  EXPECT_EQ(d["tags"], json::array());
  // 120 characters (counted as characters, not bytes) pass, 121 do not
  std::string e120;
  for (int k = 0; k < 120; ++k) e120 += "\u00e9";
  EXPECT_TRUE(validate_job({{"scene", "box_settle"}, {"name", e120}}).empty());
  auto errs = validate_job({{"scene", "box_settle"}, {"name", e120 + "x"}});
  ASSERT_EQ(errs.size(), 1u);
  EXPECT_EQ(errs[0].pointer, "/name");
  EXPECT_EQ(errs[0].message, "must be at most 120 characters");
  EXPECT_TRUE(has_error(validate_job({{"scene", "box_settle"}, {"name", "a\tb"}}), "/name"));
  EXPECT_TRUE(has_error(validate_job({{"scene", "box_settle"}, {"name", 3}}), "/name"));
  // each bad tag by its index; a repeated one; too many; not an array
  errs = validate_job({{"scene", "box_settle"}, {"tags", json::array({"ok", "", "sp ace", "ok", std::string(41, 'x'), 3})}});
  std::vector<std::string> where;
  for (auto& e : errs) where.push_back(e.pointer);
  EXPECT_EQ(where, (std::vector<std::string>{"/tags/1", "/tags/2", "/tags/3", "/tags/4", "/tags/5"}));
  EXPECT_EQ(errs[2].message, "repeats the tag \"ok\"");
  EXPECT_TRUE(validate_job({{"scene", "box_settle"}, {"tags", json::array({std::string(40, 'x')})}}).empty());
  json many = json::array();
  for (int k = 0; k < 17; ++k) many.push_back("t" + std::to_string(k));
  errs = validate_job({{"scene", "box_settle"}, {"tags", many}});
  ASSERT_EQ(errs.size(), 1u);
  EXPECT_EQ(errs[0].pointer, "/tags");
  EXPECT_TRUE(has_error(validate_job({{"scene", "earth_pressure"}, {"tags", "one"}}), "/tags"));
}

TEST(JobSchema, CrossFieldChecks) {
  auto errs = validate_job({{"scene", "box_settle"}, {"params", {{"r_min", 0.002}, {"r_max", 0.001}}}});
  EXPECT_TRUE(has_error(errs, "/params/r_max"));
  errs = validate_job({{"scene", "box_settle"}, {"params", {{"box", {0.001, 0.1, 0.1}}}}});
  EXPECT_TRUE(has_error(errs, "/params/box/0"));
  // a fixed time step above the stable estimate is rejected before the run
  errs = validate_job({{"scene", "earth_pressure"}, {"numerics", {{"dt", 1e-3}}}});
  ASSERT_TRUE(has_error(errs, "/numerics/dt"));
  EXPECT_NE(errs[0].message.find("stable estimate"), std::string::npos);
}

TEST(JobSchema, CatalogListsEveryFieldWithUnitAndDefault) {
  const json c = scenes_catalog();
  ASSERT_EQ(c["scenes"].size(), 4u);  // earth_pressure, box_settle, triaxial, biaxial
  for (auto& sc : c["scenes"]) {
    EXPECT_FALSE(sc["fields"].empty());
    for (auto& f : sc["fields"]) {
      EXPECT_TRUE(f.contains("unit")) << f.dump();
      EXPECT_TRUE(f.contains("default")) << f.dump();
      EXPECT_TRUE(validate_job(sc["defaults"]).empty());
    }
  }
  EXPECT_THROW(default_job("nope"), std::invalid_argument);
}

TEST(JobSchema, LimitsAreEnforcedWithTheLimitStated) {
  JobLimits lim;
  lim.max_particles = 1000;
  auto errs = check_limits(normalize_job({{"scene", "earth_pressure"}}), lim);
  ASSERT_EQ(errs.size(), 1u);
  EXPECT_EQ(errs[0].pointer, "/params/count");
  EXPECT_NE(errs[0].message.find("1000"), std::string::npos);
  // an element test's steps: its shear time axial_strain_end / strain_rate over dt
  lim = JobLimits{};
  lim.max_steps = 1000;
  errs = check_limits(normalize_job({{"scene", "triaxial"}}), lim);
  ASSERT_EQ(errs.size(), 1u);
  EXPECT_EQ(errs[0].pointer, "/params/axial_strain_end");
  EXPECT_NE(errs[0].message.find("shear time 0.15 s"), std::string::npos) << errs[0].message;
}

}  // namespace
}  // namespace api

namespace api {
namespace {

TEST(JobSchema, LayerIsPlanarOrBetweenSideWallsAtLeastTheLargestGrainApart) {
  EXPECT_TRUE(validate_job({{"scene", "earth_pressure"}, {"params", {{"layer", "walls"}}}}).empty());
  EXPECT_EQ(normalize_job({{"scene", "earth_pressure"}})["params"]["layer"], "planar");
  auto errs = validate_job({{"scene", "earth_pressure"}, {"params", {{"layer", "thick"}}}});
  EXPECT_TRUE(has_error(errs, "/params/layer"));
  errs = validate_job({{"scene", "earth_pressure"}, {"params", {{"layer", "walls"}, {"layer_depth", 1.2}}}});
  EXPECT_TRUE(has_error(errs, "/params/layer_depth"));
}

}  // namespace
}  // namespace api

namespace api {
namespace {

// The catalog's preset errors are the published tables' (docs/benchmarks_accuracy_*.csv, read
// here independently of the build's embedding): the default preset (sweep row dt0.8) against the
// reference, and against the quasi-static limit per packing.
TEST(JobSchema, PresetErrorsAreThoseOfThePublishedTables) {
  auto lines = [](const std::string& name) {
    std::ifstream f(std::string(DEMD_SOURCE_DIR) + "/docs/" + name);
    std::vector<std::string> out;
    for (std::string l; std::getline(f, l);) out.push_back(l);
    return out;
  };
  auto fields = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) out.push_back(x);
    return out;
  };
  auto column = [&](const std::vector<std::string>& header, const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const auto summary = lines("benchmarks_accuracy_summary.csv");
  ASSERT_GT(summary.size(), 1u);
  const auto head = fields(summary[0]);
  const json& e = accuracy_preset("default").error;
  bool found = false;
  for (std::size_t r = 1; r < summary.size(); ++r) {
    const auto row = fields(summary[r]);
    if (row.empty() || row[0] != "dt0.8") continue;
    found = true;
    EXPECT_NEAR(e["K_max_pct"].get<double>(), std::stod(row[column(head, "med_abs_err_K_max")]), 0.05);
    EXPECT_NEAR(e["K_residual_pct"].get<double>(), std::stod(row[column(head, "med_abs_err_K_residual")]), 0.05);
  }
  EXPECT_TRUE(found) << "no row dt0.8 in the summary table";
  const auto limit = lines("benchmarks_accuracy_joint_limit.csv");
  const auto lh = fields(limit.at(0));
  std::vector<double> per_seed;
  for (std::size_t r = 1; r < limit.size(); ++r) {
    const auto row = fields(limit[r]);
    if (row.size() > column(lh, "err_default_pct") && row[0] == "K_residual" && row[2] == "joint" &&
        row[3] == "yes" && row[4] == "5mm" && !row[column(lh, "err_default_pct")].empty())
      per_seed.push_back(std::stod(row[column(lh, "err_default_pct")]));
  }
  const json& lim = e.at("against_limit");
  ASSERT_EQ(lim.at("K_residual_pct_per_packing").size(), per_seed.size());
  for (std::size_t k = 0; k < per_seed.size(); ++k)
    EXPECT_NEAR(lim["K_residual_pct_per_packing"][k].get<double>(), per_seed[k], 0.05);
  EXPECT_GT(lim.at("K_residual_pct").get<double>(), 0);  // the default errs above the limit
}

}  // namespace
}  // namespace api
