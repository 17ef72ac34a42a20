// job_schema.cc: one table of fields drives defaults, validation and the published JSON Schema.
#include "api/job_schema.h"

#include <algorithm>
#include <map>

#include "api/accuracy_tables.h"
#include "api/csv_table.h"
#include "api/median.h"

#include <cctype>
#include <cmath>
#include <sstream>

namespace api {
namespace {

using nlohmann::json;

// kName: a job's optional name (kMaxName characters, no control characters); kTags: its
// optional tags (at most kMaxTags distinct tags of 1..kMaxTag characters from kTagChars).
enum class Type { kNumber, kInteger, kBool, kString, kEnum, kNumberArray, kName, kTags };
constexpr std::size_t kMaxName = 120, kMaxTags = 16, kMaxTag = 40;

struct Field {
  const char* pointer;      // JSON pointer inside the job
  Type type;
  json def;                 // default value
  double lo, hi;            // allowed range (numbers; array elements)
  bool lo_open, hi_open;    // exclusive bounds
  const char* unit;         // SI unit, "-" for dimensionless
  const char* help;
  std::vector<std::string> choices;  // kEnum
};

const double kInf = std::numeric_limits<double>::infinity();

// Fields shared by every scene (numerics, output).
std::vector<Field> common_fields() {
  return {
      {"/numerics/preset", Type::kEnum, "default", 0, 0, false, false, "-",
       "accuracy preset: sets dt_safety, the wall velocity, the mass scaling and the damping where not given; GET /scenes states its measured error (docs/performance.md)",
       {"fast", "default", "reference", "accurate", "balanced"}},
      {"/numerics/dt", Type::kNumber, 0.0, 0, 1, false, false, "s",
       "time step; 0 = dt_safety x stable estimate", {}},
      {"/numerics/dt_safety", Type::kNumber, 0.0, 0, 1, true, false, "-",
       "safety factor on the stable time step; 0 = from the preset", {}},
      {"/numerics/damping", Type::kNumber, 0.08, 0, 1, false, true, "-",
       "Cundall local damping alpha (paper eq. 7); under a moving wall its drag raises K as alpha x wall speed (docs/performance.md, Local damping)", {}},
      {"/numerics/contact_damping", Type::kNumber, 0.0, 0, 1, false, true, "-",
       "normal viscous damping ratio zeta of a dashpot beside each contact's normal spring, not in the paper's law (0 = none; the layer's planar step only; earth_pressure settles without it, a biaxial test compacts with it; docs/physics.md, Contact damping)", {}},
      {"/numerics/skin", Type::kNumber, 0.0, 0, 1, false, false, "m",
       "Verlet skin (changes no result, only the speed); 0 = 0.3 x mean radius while "
       "settling, 0.1 x in the push and in the element tests", {}},
      {"/numerics/mass_scaling", Type::kNumber, 1.0, 1, 1e6, false, false, "-",
       "inertial density scaling: mass and inertia in Newton's law x this, weight unchanged; "
       "dt grows by its square root (docs/physics.md)", {}},
      {"/numerics/threads", Type::kInteger, 0, 0, 256, false, false, "-",
       "engine threads; 0 = the runner's choice (its threads, one below 1,000 grains; it "
       "switches to one thread while that runs faster)", {}},
      {"/numerics/rolling", Type::kBool, true, 0, 0, false, false, "-",
       "contact moments (paper eqs. 5-6)", {}},
      {"/numerics/twisting", Type::kBool, false, 0, 0, false, false, "-",
       "twisting moment about the normal (off in the paper)", {}},
      {"/numerics/rolling_limit_radius", Type::kEnum, "mean", 0, 0, false, false, "-",
       "radius in the rolling cap: mean (paper eq. 6) or min (YADE's code)", {"mean", "min"}},
      {"/numerics/reuse_packing", Type::kBool, true, 0, 0, false, false, "-",
       "start from the settled packing of an earlier job with the same generation and settling "
       "parameters when the cache holds one (the results are bitwise those of settling again; "
       "docs/physics.md, \"Settled packings are reused\")", {}},
      {"/numerics/rolling_law", Type::kEnum, "incremental", 0, 0, false, false, "-",
       "form of the contact moment law: incremental (paper eqs. 5-6: M <- M - K_r dtheta, capped "
       "irreversibly), elastic (M = -K_r theta, no cap: YADE to November 2010) or total "
       "(M = -K_r theta capped, not irreversible: YADE's total form); docs/physics.md",
       {"incremental", "elastic", "total"}},
      {"/numerics/max_overlap_ratio", Type::kNumber, 0.5, 0, 1, true, false, "-",
       "stability guard: largest overlap / radius before the run is stopped", {}},
      {"/output/frames_at", Type::kNumberArray, json::array({0.02, 0.045, 0.06, 0.09, 0.15}), 0, 10,
       false, false, "-", "u/h (box_settle: time; triaxial, biaxial: axial strain) at which frames are taken", {}},
      {"/output/frame_every", Type::kNumber, 0.01, 0, 10, false, false, "-",
       "regular frame cadence in u/h (box_settle: s; triaxial, biaxial: axial strain); 0 = none", {}},
      {"/output/series_every", Type::kNumber, 1e-4, 0, 1, true, false, "-",
       "series sampling interval in u/h (box_settle: s; triaxial, biaxial: axial strain)", {}},
      {"/output/window", Type::kNumber, 5.0, 1, 100, false, false, "d50",
       "averaging window for grids, in units of d50", {}},
      {"/output/stride", Type::kNumber, 1.0, 0.1, 100, false, false, "d50",
       "window stride for grids, in units of d50", {}},
      {"/priority", Type::kInteger, 0, -1000, 1000, false, false, "-",
       "queue priority (higher runs first)", {}},
      {"/version", Type::kInteger, 1, 1, 1, false, false, "-", "job schema version", {}},
      {"/name", Type::kName, "", 0, 0, false, false, "-",
       "a name for the job (what it is for); shown in the list and searched by GET /jobs?q=", {}},
      {"/tags", Type::kTags, json::array(), 0, 0, false, false, "-",
       "labels for grouping and filtering jobs (GET /jobs?tag=T)", {}},
  };
}

std::vector<Field> material_fields() {
  return {
      {"/params/material/E_c", Type::kNumber, 0.3e9, 0, 1e13, true, false, "Pa",
       "contact modulus E_c (paper eq. 3)", {}},
      {"/params/material/nu_c", Type::kNumber, 0.3, 0, 10, true, false, "-",
       "stiffness ratio K_s/K_n (paper eq. 3)", {}},
      {"/params/material/friction_deg", Type::kNumber, 18.0, 0, 90, false, true, "deg",
       "inter-particle friction angle mu (paper eq. 4)", {}},
      {"/params/material/beta", Type::kNumber, 0.7, 0, 100, false, false, "-",
       "rolling stiffness coefficient (paper eq. 5)", {}},
      {"/params/material/eta", Type::kNumber, 0.4, 0, 100, false, false, "-",
       "rolling limit coefficient (paper eq. 6)", {}},
      {"/params/material/density", Type::kNumber, 2600.0, 0, 1e6, true, false, "kg/m^3",
       "grain density (paper: 25.5 kN/m^3)", {}},
  };
}

std::vector<Field> earth_pressure_fields() {
  std::vector<Field> f = {
      {"/params/preset", Type::kEnum, "d50_5mm", 0, 0, false, false, "-",
       "grain-size preset of the paper: sets d50 and count unless they are given",
       {"d50_5mm", "d50_2mm", "d50_1mm"}},
      {"/params/d50", Type::kNumber, 0.005, 1e-4, 0.05, false, false, "m",
       "mean grain diameter; diameters uniform in [0.5, 1.5] d50", {}},
      {"/params/count", Type::kInteger, 2600, 10, 2000000, false, false, "-", "number of grains", {}},
      {"/params/wall_velocity", Type::kNumber, 0.05, 0, 10, true, false, "m/s",
       "wall translation speed (quasi-static: see the inertial number in the summary)", {}},
      {"/params/loading/mode", Type::kEnum, "constant", 0, 0, false, false, "-",
       "how the wall is driven: constant (wall_velocity throughout), adaptive (wall_velocity "
       "lowered while the unbalanced-force ratio exceeds loading.unbalanced, down to "
       "loading.min_speed x it), stepwise (steps of loading.step in u/h, each held until the "
       "ratio is below loading.unbalanced; K sampled there); docs/physics.md",
       {"constant", "adaptive", "stepwise"}},
      {"/params/loading/unbalanced", Type::kNumber, 0.01, 0, 1, true, false, "-",
       "unbalanced-force ratio the adaptive and stepwise loadings keep the body below", {}},
      {"/params/loading/min_speed", Type::kNumber, 1.0 / 16, 0, 1, true, false, "-",
       "adaptive: the slowest wall speed, as a fraction of wall_velocity", {}},
      {"/params/loading/step", Type::kNumber, 0.001, 0, 0.1, true, false, "-",
       "stepwise: wall displacement per step, u/h", {}},
      {"/params/loading/max_hold", Type::kNumber, 0.02, 0, 10, true, false, "s",
       "stepwise: longest hold of one step (simulated time); a hold that ends here is counted "
       "in the summary's loading.holds_out_of_balance", {}},
      {"/params/wall_ramp", Type::kNumber, 0.002, 0, 0.1, false, false, "-",
       "u/h over which the wall speeds up from rest to wall_velocity (v ~ sqrt(u), as at constant "
       "acceleration); 0 = full speed at once", {}},
      {"/params/u_over_h_end", Type::kNumber, 0.15, 0, 1, true, false, "-",
       "normalised wall displacement u/h at which the push ends", {}},
      {"/params/seed", Type::kInteger, 1, 0, 2147483647, false, false, "-", "random seed", {}},
      {"/params/mode", Type::kEnum, "passive", 0, 0, false, false, "-",
       "passive: wall pushed into the backfill; active: moved away", {"passive", "active"}},
      {"/params/length", Type::kNumber, 0.4, 0.01, 10, false, false, "m", "sand body length", {}},
      {"/params/height", Type::kNumber, 0.2, 0.01, 10, false, false, "m", "wall height h", {}},
      {"/params/boundary", Type::kEnum, "rough_grains", 0, 0, false, false, "-",
       "wall and bottom: rows of fixed grains (rough_grains), no-slip planes, or frictional planes",
       {"rough_grains", "no_slip", "frictional"}},
      {"/params/wall_friction_deg", Type::kNumber, 18.0, 0, 90, false, true, "deg",
       "friction angle of wall and bottom planes (boundary = frictional)", {}},
      {"/params/wall_grain_clearance", Type::kNumber, 0.1, 0, 10, false, false, "d50",
       "rough_grains: gap between the bottom row and the lowest grain on the wall", {}},
      {"/params/bottom_grain_diameter", Type::kNumber, 0.5, 0.1, 2, false, false, "d50",
       "rough_grains: diameter of the fixed grains of the bottom row", {}},
      {"/params/layer", Type::kEnum, "planar", 0, 0, false, false, "-",
       "planar: grain centres in one plane, in-plane motion (the layer step); walls: spheres free "
       "in 3D between two frictionless side walls layer_depth apart, which keep the contact "
       "moments as the far end does (the general 3D step, about 12 times slower). K and the void "
       "ratios keep the layer depth d50 either way",
       {"planar", "walls"}},
      {"/params/layer_depth", Type::kNumber, 1.5, 1.5, 2, false, false, "d50",
       "layer = walls: distance between the side walls (at least the largest diameter, 1.5 d50; "
       "the rough grains cover at most 2 d50)", {}},
      {"/params/gamma", Type::kNumber, 16750.0, 0, 1e6, true, false, "N/m^3",
       "unit weight used to normalise K = 2 E_h / (gamma h^2 d50)", {}},
      {"/params/settle_friction_deg", Type::kNumber, 9.0, 0, 90, false, true, "deg",
       "friction while settling (lower: denser; 9 deg gives e0 ~ 0.6, the paper's medium-dense "
       "0.625); rolling resistance is off while settling", {}},
      {"/params/settle_damping", Type::kNumber, 0.3, 0, 1, false, true, "-",
       "Cundall damping while settling (the push uses numerics.damping)", {}},
      {"/params/settle_gravity_factor", Type::kNumber, 10.0, 1, 100, false, false, "-",
       "gravity multiplier during deposition (then equilibrium is found at 1 g)", {}},
      {"/params/settle_release_time", Type::kNumber, 0.0, 0, 1, false, false, "s",
       "after the deposition, gravity falls from settle_gravity_factor g to g linearly over this "
       "time (0: at once)", {}},
      {"/params/generation_area_fraction", Type::kNumber, 0.40, 0.05, 0.6, false, false, "-",
       "area fraction at which the grains are generated at random (the box above the bottom is "
       "as tall as that needs; discs jam near 0.55)", {}},
      {"/params/trim_to_height", Type::kBool, true, 0, 0, false, false, "-",
       "after settling, remove grains whose centres lie above the wall height h", {}},
      {"/params/settle_max_unbalanced", Type::kNumber, 0.01, 0, 1, true, false, "-",
       "settling ends when the unbalanced force ratio falls below this", {}},
      {"/params/settle_max_time", Type::kNumber, 2.0, 0, 100, true, false, "s",
       "simulated time limit of settling (a release, settle_release_time, still runs to its end)", {}},
      {"/params/packing", Type::kString, "", 0, 0, false, false, "-",
       "start from given grains instead of generating: \"upload:ID\" (a CSV x,y,z,r uploaded "
       "with POST /api/v1/packings; dem submit uploads a local file itself), \"job:ID\" (an "
       "earlier job's settled packing), or a path: on the daemon only inside its --packing-dir; "
       "with dem run a local CSV or demd HDF5 result (its last frame)", {}},
  };
  for (auto& m : material_fields()) f.push_back(m);
  return f;
}

std::vector<Field> box_fields() {
  std::vector<Field> f = {
      {"/params/count", Type::kInteger, 500, 1, 2000000, false, false, "-", "number of grains", {}},
      {"/params/r_min", Type::kNumber, 0.0005, 1e-6, 1, false, false, "m", "smallest radius", {}},
      {"/params/r_max", Type::kNumber, 0.0015, 1e-6, 1, false, false, "m", "largest radius", {}},
      {"/params/box", Type::kNumberArray, json::array({0.05, 0.1, 0.05}), 1e-5, 100, false, false,
       "m", "box size [x, y, z] (generation volume)", {}},
      {"/params/planar", Type::kBool, true, 0, 0, false, false, "-",
       "one-grain layer in x-y (out-of-plane motion blocked)", {}},
      {"/params/seed", Type::kInteger, 1, 0, 2147483647, false, false, "-", "random seed", {}},
      {"/params/duration", Type::kNumber, 0.05, 0, 1000, true, false, "s", "simulated time", {}},
  };
  for (auto& m : material_fields()) f.push_back(m);
  return f;
}

// The element tests (scene_element_test_driver.cc): triaxial (3D, six walls) and biaxial (the
// one-grain layer, four walls); the layer's defaults are its own where they differ.
std::vector<Field> element_fields(bool planar) {
  std::vector<Field> f = {
      {"/params/d50", Type::kNumber, 0.005, 1e-4, 0.05, false, false, "m",
       "mean grain diameter; diameters uniform in [0.5, 1.5] d50 (as earth_pressure)", {}},
      {"/params/count", Type::kInteger, planar ? 800 : 1000, 10, 2000000, false, false, "-",
       "number of grains", {}},
      {"/params/seed", Type::kInteger, 1, 0, 2147483647, false, false, "-", "random seed", {}},
      {"/params/initial_fraction", Type::kNumber, planar ? 0.4 : 0.3, 0.01, 0.9, false, false, "-",
       "solid fraction of the loose generation (sets the cell's size from count and d50; the "
       "layer's: area fraction); too high a fraction cannot be generated", {}},
      {"/params/aspect", Type::kNumber, 1.0, 0.25, 4, false, false, "-",
       "height / width of the generated cell", {}},
      {"/params/sigma_3", Type::kNumber, 1e5, 0, 1e9, true, false, "Pa",
       "confining stress: of the isotropic compaction, then of the lateral walls in the shear", {}},
      // the layer's lateral walls must move faster than the cell's (it dilates in one direction
      // only): at half the rate their servo's lag stays near that of the triaxial's
      {"/params/strain_rate", Type::kNumber, planar ? 0.5 : 1.0, 0, 1000, true, false, "1/s",
       "axial strain rate of the shear (the top and bottom walls at constant speed; "
       "quasi-static: see the inertial_number column)", {}},
      {"/params/axial_strain_end", Type::kNumber, 0.15, 0, 0.6, true, false, "-",
       "axial strain at which the shear ends", {}},
      {"/params/compaction_friction_deg", Type::kNumber, 0.0, 0, 90, false, true, "deg",
       "inter-particle friction while compacting: 0 gives a dense sample, the material's "
       "friction a loose one", {}},
      {"/params/stress_tolerance", Type::kNumber, 0.02, 0, 1, true, false, "-",
       "compaction ends when every wall's stress is within this fraction of sigma_3", {}},
      {"/params/compaction_unbalanced", Type::kNumber, 0.01, 0, 1, true, false, "-",
       "compaction ends when the unbalanced-force ratio is below this", {}},
      {"/params/compaction_max_time", Type::kNumber, 1.0, 0, 100, true, false, "s",
       "simulated time within which the compaction must end, else the job fails", {}},
      {"/params/compaction_rate", Type::kNumber, 2.0, 0, 1000, true, false, "1/s",
       "speed cap of the walls while compacting, as a strain rate of the cell", {}},
      {"/params/servo_gain", Type::kNumber, 0.5, 0, 1, true, false, "-",
       "fraction of a wall's force error its servo closes in one step, as if the grains did not "
       "move (docs/physics.md, element tests)", {}},
      {"/params/servo_integral_steps", Type::kNumber, 1000.0, 0, 1e7, false, false, "-",
       "integral time of the lateral walls' servo in the shear, in time steps (a PI servo: "
       "without it a wall that must keep moving lags its stress); 0 = proportional only", {}},
      {"/params/servo_max_rate", Type::kNumber, 5.0, 0, 1000, true, false, "1/s",
       "speed cap of the lateral walls in the shear, as a strain rate of the cell", {}},
      {"/params/servo_hold_tolerance", Type::kNumber, 0.1, 0, 10, true, false, "-",
       "the shear fails when a lateral stress stays off sigma_3 by more than this fraction",
       {}},
      {"/params/servo_hold_strain", Type::kNumber, 0.01, 0, 1, true, false, "-",
       "over more than this axial strain", {}},
  };
  for (auto& m : material_fields()) f.push_back(m);
  return f;
}

const std::vector<std::string>& scene_names() {
  static const std::vector<std::string> names = {"earth_pressure", "box_settle", "triaxial",
                                                 "biaxial"};
  return names;
}

// the names as the error messages list them: "earth_pressure" "box_settle" ...
std::string scene_list() {
  std::string s;
  for (auto& n : scene_names()) s += (s.empty() ? "\"" : " \"") + n + "\"";
  return s;
}

bool element_scene(const std::string& scene) { return scene == "triaxial" || scene == "biaxial"; }

std::vector<Field> fields_of(const std::string& scene) {
  std::vector<Field> f = scene == "earth_pressure" ? earth_pressure_fields()
                       : element_scene(scene)      ? element_fields(scene == "biaxial")
                                                   : box_fields();
  for (auto& c : common_fields()) f.push_back(c);
  return f;
}

std::string range_text(const Field& f) {
  std::ostringstream os;
  if (f.type == Type::kName) return "at most " + std::to_string(kMaxName) + " characters, no control characters";
  if (f.type == Type::kTags)
    return "at most " + std::to_string(kMaxTags) + " distinct tags of 1 to " + std::to_string(kMaxTag) +
           " characters from A-Z a-z 0-9 _ . : -";
  if (f.type == Type::kEnum) {
    os << "one of";
    for (auto& c : f.choices) os << " \"" << c << "\"";
    return os.str();
  }
  os << (f.lo_open ? "(" : "[") << f.lo << ", ";
  if (std::isinf(f.hi)) os << "inf"; else os << f.hi;
  os << (f.hi_open ? ")" : "]");
  if (std::string(f.unit) != "-") os << " " << f.unit;
  return os.str();
}

bool in_range(const Field& f, double v) {
  if (!std::isfinite(v)) return false;
  if (f.lo_open ? !(v > f.lo) : !(v >= f.lo)) return false;
  if (f.hi_open ? !(v < f.hi) : !(v <= f.hi)) return false;
  return true;
}

void check_value(const Field& f, const json& v, std::vector<FieldError>& errs) {
  const std::string p = f.pointer;
  switch (f.type) {
    case Type::kNumber:
    case Type::kInteger: {
      if (!v.is_number()) { errs.push_back({p, std::string("must be a number in ") + range_text(f)}); return; }
      if (f.type == Type::kInteger && !v.is_number_integer()) {
        const double d = v.get<double>();
        if (std::floor(d) != d) { errs.push_back({p, "must be an integer in " + range_text(f)}); return; }
      }
      if (!in_range(f, v.get<double>())) errs.push_back({p, "must be in " + range_text(f)});
      return;
    }
    case Type::kBool:
      if (!v.is_boolean()) errs.push_back({p, "must be true or false"});
      return;
    case Type::kString:
      if (!v.is_string()) errs.push_back({p, "must be a string"});
      else if (v.get<std::string>().size() > 4096) errs.push_back({p, "must be at most 4096 characters"});
      return;
    case Type::kEnum:
      if (!v.is_string()) { errs.push_back({p, "must be " + range_text(f)}); return; }
      for (auto& c : f.choices) if (v.get<std::string>() == c) return;
      errs.push_back({p, "must be " + range_text(f)});
      return;
    case Type::kName: {
      if (!v.is_string()) { errs.push_back({p, "must be a string of " + range_text(f)}); return; }
      const std::string& s = v.get_ref<const std::string&>();
      std::size_t chars = 0;  // code points (the parser accepts only valid UTF-8)
      bool control = false;
      for (unsigned char c : s) {
        chars += (c & 0xC0) != 0x80;
        control |= c < 0x20 || c == 0x7F;
      }
      if (chars > kMaxName) errs.push_back({p, "must be at most " + std::to_string(kMaxName) + " characters"});
      else if (control) errs.push_back({p, "must not contain control characters"});
      return;
    }
    case Type::kTags: {
      if (!v.is_array()) { errs.push_back({p, "must be an array of tags: " + range_text(f)}); return; }
      if (v.size() > kMaxTags) { errs.push_back({p, "must have at most " + std::to_string(kMaxTags) + " tags"}); return; }
      for (std::size_t k = 0; k < v.size(); ++k) {
        const std::string pk = p + "/" + std::to_string(k);
        bool ok = v[k].is_string() && !v[k].get_ref<const std::string&>().empty() &&
                  v[k].get_ref<const std::string&>().size() <= kMaxTag;
        if (ok)
          for (char c : v[k].get_ref<const std::string&>())
            ok &= std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == ':' || c == '-';
        if (!ok) { errs.push_back({pk, "must be a tag of 1 to " + std::to_string(kMaxTag) + " characters from A-Z a-z 0-9 _ . : -"}); continue; }
        for (std::size_t i = 0; i < k; ++i)
          if (v[i] == v[k]) { errs.push_back({pk, "repeats the tag \"" + v[k].get<std::string>() + "\""}); break; }
      }
      return;
    }
    case Type::kNumberArray:
      if (!v.is_array()) { errs.push_back({p, "must be an array of numbers in " + range_text(f)}); return; }
      if (v.size() > 1000) { errs.push_back({p, "must have at most 1000 elements"}); return; }
      for (std::size_t k = 0; k < v.size(); ++k)
        if (!v[k].is_number() || !in_range(f, v[k].get<double>()))
          errs.push_back({p + "/" + std::to_string(k), "must be a number in " + range_text(f)});
      return;
  }
}

// Reports members of an object that no field of the schema names.
void check_unknown(const json& obj, const std::string& prefix, const std::vector<Field>& fields,
                   std::vector<FieldError>& errs) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (prefix.empty() && it.key() == "scene") continue;
    std::string key;  // RFC 6901 escaping of the member name: ~ as ~0, / as ~1
    for (char c : it.key()) key += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
    const std::string p = prefix + "/" + key;
    bool known = false, is_parent = false;
    for (auto& f : fields) {
      const std::string fp = f.pointer;
      if (fp == p) known = true;
      else if (fp.compare(0, p.size() + 1, p + "/") == 0) is_parent = true;
    }
    if (known) continue;
    if (is_parent) {
      if (!it.value().is_object()) errs.push_back({p, "must be an object"});
      else check_unknown(it.value(), p, fields, errs);
      continue;
    }
    errs.push_back({p, "unknown field"});
  }
}

}  // namespace

namespace {
// P-wave time step estimate [s] of a normalised job, before any grain exists: the smallest
// possible radius (box_settle r_min; earth_pressure 0.25 d50, diameters from 0.5 d50) over the
// wave speed sqrt(E_c / rho) with the inertial density rho x mass_scaling (core pwave_dt)
double pwave_estimate(const json& n) {
  const json& p = n["params"];
  const double rmin = n["scene"] == "box_settle" ? p["r_min"].get<double>() : 0.25 * p["d50"].get<double>();
  const double rho = p["material"]["density"].get<double>() * n["numerics"]["mass_scaling"].get<double>();
  return rmin / std::sqrt(p["material"]["E_c"].get<double>() / rho);
}
}  // namespace

std::vector<FieldError> validate_job(const json& job) {
  std::vector<FieldError> errs;
  if (!job.is_object()) return {{"", "the job must be a JSON object"}};
  if (!job.contains("scene")) return {{"/scene", "required: one of " + scene_list()}};
  if (!job["scene"].is_string()) return {{"/scene", "must be a string"}};
  const std::string scene = job["scene"].get<std::string>();
  bool known = false;
  for (auto& s : scene_names()) known |= s == scene;
  if (!known) return {{"/scene", "unknown scene \"" + scene + "\"; one of " + scene_list()}};
  const auto fields = fields_of(scene);
  // (no copy of the job: copying is recursive, and a body may nest arrays 100000 deep)
  check_unknown(job, "", fields, errs);
  for (auto& f : fields) {
    const json::json_pointer ptr(f.pointer);
    if (job.contains(ptr)) check_value(f, job.at(ptr), errs);
  }
  if (!errs.empty()) return errs;
  // cross-field checks
  const json n = normalize_job(job);
  const json& p = n["params"];
  // the dashpot is in the layer's planar law only (core/contact_law.h); where the accurate
  // preset brought it, the preset is named
  const bool spatial = (scene == "box_settle" && !p["planar"].get<bool>()) || scene == "triaxial" ||
                       (scene == "earth_pressure" && p["layer"] == "walls");
  if (spatial && n["numerics"]["contact_damping"].get<double>() > 0) {
    const bool given = job.contains(json::json_pointer("/numerics/contact_damping"));
    errs.push_back({given ? "/numerics/contact_damping" : "/numerics/preset",
                    given ? "must be 0 for a 3D scene (the dashpot is in the one-grain layer's planar law only)"
                          : "this preset's contact dashpot needs the one-grain layer's planar step (a 3D scene has none)"});
  }
  if (scene == "box_settle") {
    if (p["r_max"].get<double>() < p["r_min"].get<double>())
      errs.push_back({"/params/r_max", "must be >= /params/r_min"});
    if (p["box"].size() != 3) {
      errs.push_back({"/params/box", "must have 3 elements [x, y, z] m"});
    } else {
      for (int k = 0; k < (p["planar"].get<bool>() ? 2 : 3); ++k)
        if (p["box"][k].get<double>() < 2 * p["r_max"].get<double>())
          errs.push_back({"/params/box/" + std::to_string(k), "must be at least 2 r_max (grains larger than the box)"});
    }
  } else if (scene == "earth_pressure") {
    const double d50 = p["d50"].get<double>();
    if (p["height"].get<double>() < 10 * d50) errs.push_back({"/params/height", "must be at least 10 d50"});
    if (p["length"].get<double>() < 10 * d50) errs.push_back({"/params/length", "must be at least 10 d50"});
  }
  const double dt = n["numerics"]["dt"].get<double>();
  if (dt > 0) {
    // stable estimate for a fixed dt: P-wave time of the smallest grain (with a margin of 2:
    // the stiffness estimate of a dense packing is at most about this)
    const double est = pwave_estimate(n);
    if (dt > est) {
      std::ostringstream os;
      os << "must be at most the stable estimate " << est << " s (P-wave time of the smallest grain)";
      errs.push_back({"/numerics/dt", os.str()});
    }
  }
  return errs;
}

namespace {

// A table value rounded to one decimal (the tables carry six digits; the catalog states %).
double cell(const std::map<std::string, std::string>& row, const std::string& key) {
  auto it = row.find(key);
  if (it == row.end() || it->second.empty()) return std::nan("");
  return std::round(std::stod(it->second) * 10) / 10;
}

// A body of the accuracy sweep: its grain size, the key of its median push time, whether its
// summary's zone errors are quoted (at 5 mm the curved zone is not found: docs/validation.md),
// its body in the limit table (joint_limit.py) and the command that measured it.
struct SweepBody {
  double d50_m;
  const char* push_key;
  bool zone_errors;
  const char* limit_body;
  const char* measured_by;
};
constexpr SweepBody kSweep5mm = {
    0.005, "push_s_d50_5mm_1_thread", false, "5mm",
    "bench/accuracy/run_sweep.sh (docs/benchmarks_accuracy_summary.csv, docs/performance.md)"};
constexpr SweepBody kSweep2mm = {
    0.002, "push_s_1_thread", true, "2mm",
    "bench/accuracy/run_sweep.sh --d50 2 --seeds 1,2 (docs/benchmarks_accuracy_summary_2mm.csv, "
    "docs/performance.md)"};

// The errors of sweep row `row` against the reference of the same packings: the summary's
// medians and worst cases over the seeds (|difference| for u/h at K_max and the curved zone's
// inclination [deg], the latter over the runs that found the zone), with the median push time.
json against_reference(const std::vector<std::map<std::string, std::string>>& summary,
                       const std::string& row, const SweepBody& body) {
  for (const auto& r : summary) {
    if (r.at("setting") != row) continue;
    json e = {{"K_max_pct", cell(r, "med_abs_err_K_max")}, {"K_max_pct_worst", cell(r, "max_abs_err_K_max")},
              {"u_at_K_max", std::round(std::stod(r.at("med_abs_err_u_at_K_max")) * 1000) / 1000},
              {"K_residual_pct", cell(r, "med_abs_err_K_residual")},
              {"K_residual_pct_worst", cell(r, "max_abs_err_K_residual")},
              {"contacts_end_pct", cell(r, "med_abs_err_contacts_end")},
              {"against", "reference"}, {"seeds", std::stoi(r.at("n_seeds"))}, {"d50_m", body.d50_m},
              {"measured_by", body.measured_by}};
    e[body.push_key] = cell(r, "median_push_wall_s");
    const double incl = cell(r, "med_abs_err_incl_curved_deg");
    if (body.zone_errors && !std::isnan(incl))
      e["incl_curved_deg"] = incl, e["incl_curved_runs"] = std::stoi(r.at("n_curved_found"));
    return e;
  }
  return json::object();
}

// The errors of `preset` against the quasi-static limit of each packing of `body` (5mm, 2mm):
// the joint K0 of joint_limit.py per packing, and their median.
json against_limit(const std::string& preset, const std::string& body) {
  static const auto limit = csv_rows(kAccuracyLimitCsv);
  json lim = {{"against", "the quasi-static limit K0 of each packing (K0 + a v^p over the local damping's "
                          "wall-speed ladder and K0 + b v^q over the contact dashpot's, one K0)"},
              {"measured_by", "bench/accuracy/joint_limit.py (docs/benchmarks_accuracy_joint_limit.csv, "
                              "docs/performance.md)"}};
  for (const char* metric : {"K_max", "K_residual"}) {
    std::vector<double> per_seed, unc;
    for (const auto& r : limit) {
      if (r.at("metric") != metric || r.at("form") != "joint" || r.at("body") != body ||
          r.at("limit_determined") != "yes")
        continue;
      const double x = cell(r, "err_" + preset + "_pct");
      if (!std::isnan(x)) per_seed.push_back(x), unc.push_back(cell(r, "err_" + preset + "_unc_pct"));
    }
    if (per_seed.empty()) continue;
    lim[std::string(metric) + "_pct"] = median(per_seed);
    lim[std::string(metric) + "_pct_per_packing"] = per_seed;
    lim[std::string(metric) + "_pct_uncertainty"] = unc;
    // the packings with a determined K0 for some metric (each metric's own: its arrays' length)
    lim["seeds"] = std::max<std::size_t>(lim.value("seeds", std::size_t{0}), per_seed.size());
  }
  return lim;
}

// The preset measured as sweep row `row`: at d50 = 5 mm against the reference and the limit, and
// the same at d50 = 2 mm (at_d50_2mm).
json measured_error(const std::string& preset, const std::string& row) {
  static const auto summary = csv_rows(kAccuracySummaryCsv);
  static const auto summary_2mm = csv_rows(kAccuracySummary2mmCsv);
  json e = against_reference(summary, row, kSweep5mm);
  e["against_limit"] = against_limit(preset, kSweep5mm.limit_body);
  json f = against_reference(summary_2mm, row, kSweep2mm);
  f["against_limit"] = against_limit(preset, kSweep2mm.limit_body);
  e["at_d50_2mm"] = std::move(f);
  return e;
}

// A dashpot preset's error (sweep row `row`): measured against the limit; its push steps and
// what it is, in words.
json dashpot_error(const std::string& preset, const std::string& row, const char* steps, const char* what) {
  json e = measured_error(preset, row);
  e["d50_m"] = kSweep5mm.d50_m;
  e["seeds"] = 3;
  e["push_steps"] = steps;
  e["measured_by"] = "bench/accuracy/run_sweep.sh --settings " + row +
                     " and bench/accuracy/joint_limit.py (docs/performance.md, \"The limit from both dampings\")";
  e["note"] = std::string(what) + ": a contact dashpot, not the paper's local damping (docs/performance.md, "
              "Contact damping)";
  return e;
}

}  // namespace

const std::vector<AccuracyPreset>& accuracy_presets() {
  // Settings, and their errors: against the reference setting on the same packings (the
  // benchmark's summary tables at d50 = 5 and 2 mm, rows fast, dt0.8, reference and
  // a0_z0.3_v0.0125) and against the quasi-static limit (joint_limit.py), all embedded from
  // docs/ at build time (api/CMakeLists.txt). Almost all of the error is the wall velocity's: K
  // grows with it, while the time step has no effect above the seed scatter up to dt_safety 1
  // (docs/performance.md).
  static const std::vector<AccuracyPreset> kPresets = {
      {"fast", 0.8, 0.1, 1.0, measured_error("fast", "fast")},
      {"default", 0.8, 0.05, 1.0, measured_error("default", "dt0.8")},
      {"reference", 0.8, 0.0125, 1.0, [] {
         json e = measured_error("reference", "reference");
         json r = {{kSweep5mm.push_key, e.value(kSweep5mm.push_key, 0.0)}, {"seeds", 3},
                   {"d50_m", kSweep5mm.d50_m}, {"against_limit", e["against_limit"]},
                   {"at_d50_2mm", {{kSweep2mm.push_key, e["at_d50_2mm"].value(kSweep2mm.push_key, 0.0)},
                                   {"seeds", e["at_d50_2mm"].value("seeds", 0)}, {"d50_m", kSweep2mm.d50_m},
                                   {"against_limit", e["at_d50_2mm"]["against_limit"]},
                                   {"measured_by", kSweep2mm.measured_by}}},
                   {"note", "the wall of 0.0125 m/s, the reference of the errors above; it is not "
                            "the quasi-static limit (against_limit). The scatter between "
                            "packings (std over 3 seeds) is 41% in K_max, 25% in residual K"},
                   {"measured_by", kSweep5mm.measured_by}};
         return r;
       }()},
      // the reference's wall with a normal dashpot in place of the local damping (docs/performance.md,
      // "Contact damping"): the dashpot damps the grains' relative motion, not the body's motion
      // with the wall, and its K at 0.0125 m/s lies where the local damping's ladder ends
      {"accurate", 0.8, 0.0125, 1.0,
       dashpot_error("accurate", "a0_z0.3_v0.0125", "the reference preset's (the same wall speed and time step)",
                     "the reference's wall (0.0125 m/s) with numerics.damping 0 and numerics.contact_damping 0.3"),
       0.0, 0.3},
      // the default preset's wall with a stiffer dashpot (zeta 0.6), which takes the energy of the
      // slips fast enough for a wall four times the accurate preset's; its time step is the
      // dashpot's stable one (below dt_safety 0.8: about 1.36 times the default's steps)
      {"balanced", 0.8, 0.05, 1.0,
       dashpot_error("balanced", "a0_z0.6_v0.05", "1.36 times the default preset's (the dashpot's stable time step)",
                     "the default preset's wall (0.05 m/s) with numerics.damping 0 and numerics.contact_damping 0.6"),
       0.0, 0.6}};
  return kPresets;
}

const AccuracyPreset& accuracy_preset(const std::string& name) {
  for (const AccuracyPreset& a : accuracy_presets())
    if (name == a.name) return a;
  // the schema only lets the names above through
  return name == "default" ? accuracy_presets()[1] : accuracy_preset("default");
}

// The earth-pressure scene's grain-size presets (params.preset): the fields each sets unless the
// job gives them. All three keep the standard settling: the quick one (30 g, a 10 ms release, a
// denser start) takes 0.39-0.43 of its steps, with the same packing at d50 = 5 mm but a denser
// one at 1 mm (e0 -0.020; docs/performance.md, "Settling").
const json& grain_size_presets() {
  static const json kPresets = {
      {"d50_5mm", {{"d50", 0.005}, {"count", 2600}}},
      {"d50_2mm", {{"d50", 0.002}, {"count", 15600}}},
      {"d50_1mm", {{"d50", 0.001}, {"count", 62600}}}};
  return kPresets;
}

json normalize_job(const json& job) {
  const std::string scene = job.at("scene").get<std::string>();
  json out = {{"scene", scene}};
  for (auto& f : fields_of(scene)) {
    const json::json_pointer ptr(f.pointer);
    out[ptr] = job.contains(ptr) ? job.at(ptr) : f.def;
  }
  if (scene == "earth_pressure") {
    // the paper's grain-size presets fill their fields unless the job gives them
    const json& preset = grain_size_presets().at(out["params"]["preset"].get<std::string>());
    for (const auto& [f, v] : preset.items())
      if (!job.contains(json::json_pointer("/params/" + f))) out["params"][f] = v;
  }
  // accuracy presets (their error is measured in docs/performance.md): the time-step safety
  // factor and, for earth_pressure, the wall velocity, the mass scaling and the dampings, each
  // only where the job does not set it
  const AccuracyPreset& acc = accuracy_preset(out["numerics"]["preset"].get<std::string>());
  if (out["numerics"]["dt_safety"].get<double>() == 0) out["numerics"]["dt_safety"] = acc.dt_safety;
  if (scene == "earth_pressure") {
    if (!job.contains(json::json_pointer("/params/wall_velocity")))
      out["params"]["wall_velocity"] = acc.wall_velocity;
    if (!job.contains(json::json_pointer("/numerics/mass_scaling")))
      out["numerics"]["mass_scaling"] = acc.mass_scaling;
    // the two dampings are one choice of dissipation: the preset's pair only where the job gives
    // neither (the accurate preset with a job's damping is that damping, with no dashpot)
    if (!job.contains(json::json_pointer("/numerics/damping")) &&
        !job.contains(json::json_pointer("/numerics/contact_damping"))) {
      out["numerics"]["damping"] = acc.damping;
      out["numerics"]["contact_damping"] = acc.contact_damping;
    }
  }
  return out;
}

json default_job(const std::string& scene) {
  for (auto& s : scene_names())
    if (s == scene) return normalize_job(json{{"scene", scene}});
  throw std::invalid_argument("unknown scene \"" + scene + "\"; one of " + scene_list());
}

namespace {

// One field's JSON Schema (draft 2020-12, the dialect of OpenAPI 3.1): its type, range, choices,
// default, and its unit and help as the description (x-unit: the SI unit, "-" dimensionless).
json field_schema(const Field& f) {
  json s;
  auto bounds = [&f](json& t) {
    t[f.lo_open ? "exclusiveMinimum" : "minimum"] = f.lo;
    if (std::isfinite(f.hi)) t[f.hi_open ? "exclusiveMaximum" : "maximum"] = f.hi;
  };
  switch (f.type) {
    case Type::kNumber:
    case Type::kInteger:
      s["type"] = f.type == Type::kNumber ? "number" : "integer";
      bounds(s);
      break;
    case Type::kBool:
      s["type"] = "boolean";
      break;
    case Type::kString:
      s["type"] = "string";
      s["maxLength"] = 4096;
      break;
    case Type::kName:  // (no control characters: validate_job checks it)
      s = {{"type", "string"}, {"maxLength", kMaxName}};
      break;
    case Type::kTags:  // (distinct: validate_job checks it)
      s = {{"type", "array"}, {"maxItems", kMaxTags},
           {"items", {{"type", "string"}, {"maxLength", kMaxTag}, {"pattern", "^[A-Za-z0-9_.:-]+$"}}}};
      break;
    case Type::kEnum:
      s["type"] = "string";
      s["enum"] = f.choices;
      break;
    case Type::kNumberArray: {
      json item = {{"type", "number"}};
      bounds(item);
      s = {{"type", "array"}, {"maxItems", 1000}, {"items", item}};
      break;
    }
  }
  s["default"] = f.def;
  s["description"] = std::string(f.help) + " (" + range_text(f) + ")";
  s["x-unit"] = f.unit;
  return s;
}

// A scene's job as one JSON Schema object: the fields' pointers become nested objects that
// take no other members (validate_job reports those as unknown fields).
json scene_job_schema(const std::string& scene) {
  json s = {{"type", "object"},
            {"title", scene + " job"},
            {"required", {"scene"}},
            {"additionalProperties", false},
            {"properties", {{"scene", {{"const", scene}}}}}};
  for (const Field& f : fields_of(scene)) {
    json* obj = &s;
    std::string rest = std::string(f.pointer).substr(1);
    for (std::size_t slash; (slash = rest.find('/')) != std::string::npos; rest = rest.substr(slash + 1)) {
      json& child = (*obj)["properties"][rest.substr(0, slash)];
      if (child.is_null()) child = {{"type", "object"}, {"additionalProperties", false}, {"properties", json::object()}};
      obj = &child;
    }
    (*obj)["properties"][rest] = field_schema(f);
  }
  return s;
}

}  // namespace

json job_json_schema() {
  json one_of = json::array();
  for (auto& name : scene_names()) {
    one_of.push_back(scene_job_schema(name));
  }
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", "demd job"},
          {"description", "A job: the scene and its params, numerics and output; every member "
                          "left out takes its default. validate_job also checks what a schema "
                          "cannot: box_settle r_max >= r_min and a box of at least 2 r_max, "
                          "earth_pressure height and length of at least 10 d50, a fixed "
                          "numerics.dt below the P-wave estimate"},
          {"type", "object"},
          {"required", {"scene"}},
          {"properties", {{"scene", {{"enum", scene_names()}}}}},
          {"oneOf", one_of}};
}

json scenes_catalog() {
  json scenes = json::array();
  for (auto& name : scene_names()) {
    json fields = json::array();
    for (auto& f : fields_of(name)) {
      json e = {{"pointer", f.pointer}, {"default", f.def}, {"unit", f.unit}, {"help", f.help},
                {"range", range_text(f)}};
      const char* t = f.type == Type::kNumber ? "number" : f.type == Type::kInteger ? "integer"
                    : f.type == Type::kBool ? "boolean" : f.type == Type::kNumberArray ? "array"
                    : f.type == Type::kTags ? "tags" : "string";
      e["type"] = t;
      if (f.type == Type::kName) e["max_length"] = kMaxName;
      if (f.type == Type::kTags) {
        e["max_items"] = kMaxTags;
        e["max_length"] = kMaxTag;
      }
      if (f.type == Type::kEnum) e["enum"] = f.choices;
      if (f.type == Type::kNumber || f.type == Type::kInteger || f.type == Type::kNumberArray) {
        e["minimum"] = f.lo;
        if (std::isfinite(f.hi)) e["maximum"] = f.hi;
        e["exclusive_minimum"] = f.lo_open;
        e["exclusive_maximum"] = f.hi_open;
      }
      fields.push_back(e);
    }
    json sc = {{"name", name}, {"defaults", default_job(name)}, {"fields", fields}};
    if (name == "earth_pressure") {
      sc["description"] = "Passive (or active) earth pressure behind a very rough translating wall, "
                          "one-grain layer (Widulinski, Kozicki, Tejchman, seed paper)";
      sc["presets"] = grain_size_presets();
    } else if (name == "triaxial") {
      sc["description"] = "Drained triaxial compression of spheres in a cell of six servo-controlled "
                          "rigid walls: isotropic compaction to sigma_3, then axial strain at "
                          "constant rate; friction and dilatancy angles in the summary";
    } else if (name == "biaxial") {
      sc["description"] = "Biaxial (plane-strain) compression of the seed scene's one-grain layer "
                          "between four servo-controlled walls; its friction angle beside the "
                          "Rankine and Coulomb passive K";
    } else {
      sc["description"] = "N spheres generated at random in a box and settled under gravity";
    }
    json presets = json::object();
    for (const AccuracyPreset& a : accuracy_presets()) {
      json e = {{"dt_safety", a.dt_safety}};
      if (name == "earth_pressure") {
        e["wall_velocity"] = a.wall_velocity;
        e["mass_scaling"] = a.mass_scaling;
        e["damping"] = a.damping;
        e["contact_damping"] = a.contact_damping;
        e["error"] = a.error;
      }
      presets[a.name] = e;
    }
    sc["accuracy_presets"] = presets;
    scenes.push_back(sc);
  }
  return {{"version", 1}, {"scenes", scenes}, {"schema", job_json_schema()}};
}

std::vector<FieldError> check_limits(const json& n, const JobLimits& lim) {
  std::vector<FieldError> errs;
  const long long count = n["params"]["count"].get<long long>();
  if (count > lim.max_particles)
    errs.push_back({"/params/count", "exceeds this server's limit of " + std::to_string(lim.max_particles) + " grains"});
  // steps: a lower bound (the P-wave estimate bounds the time step from above)
  const json& p = n["params"];
  const json& num = n["numerics"];
  const bool box = n["scene"] == "box_settle";
  const bool element = element_scene(n["scene"].get<std::string>());
  const double est = pwave_estimate(n);
  const double dt = num["dt"].get<double>() > 0 ? num["dt"].get<double>() : num["dt_safety"].get<double>() * est;
  const double t = box       ? p["duration"].get<double>()
                   : element ? p["axial_strain_end"].get<double>() / p["strain_rate"].get<double>()
                             : p["u_over_h_end"].get<double>() * p["height"].get<double>() / p["wall_velocity"].get<double>();
  const double steps = t / dt;
  if (steps > static_cast<double>(lim.max_steps)) {
    std::ostringstream os;
    os << "needs at least " << steps << " time steps (" << (box ? "duration" : element ? "shear time" : "push time")
       << " " << t << " s / dt " << dt << " s); this server's limit is " << lim.max_steps << " steps";
    errs.push_back({box ? "/params/duration" : element ? "/params/axial_strain_end" : "/params/u_over_h_end", os.str()});
  }
  return errs;
}

}  // namespace api
