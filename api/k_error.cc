// k_error.cc: see k_error.h.
#include "api/k_error.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "api/accuracy_tables.h"
#include "api/csv_table.h"
#include "api/median.h"
#include "api/job_schema.h"

namespace api {

using nlohmann::json;

namespace {

using Row = std::map<std::string, std::string>;

double num(const Row& r, const std::string& key) {
  auto it = r.find(key);
  return it == r.end() || it->second.empty() ? std::nan("") : std::stod(it->second);
}

// to one decimal, as the catalog states its %: x10, rounded, /10 (it then prints with one decimal)
double round1(double x) { return std::round(x * 10) / 10; }

// The accuracy preset whose damping (local and contact) the job has, or null: the tables
// measured those dampings only.
const AccuracyPreset* damping_preset(const json& job) {
  const double a = job["numerics"]["damping"], z = job["numerics"]["contact_damping"];
  for (const AccuracyPreset& p : accuracy_presets())
    if (p.damping == a && p.contact_damping == z) return &p;
  return nullptr;
}

// The bodies the tables measured: the seed scene at d50 = 5 mm (its defaults) and at 2 mm (the
// d50_2mm grain-size preset's defaults), by their rows' "body" in the limit table.
struct Body {
  const char* name;          // the limit table's body
  const char* label;         // its grain size in words
  const char* grain_preset;  // params.preset of the measured job ("": none)
  const char* preset_key;    // where an accuracy preset's error holds this body's ("": its top)
  double d50;                // [m]
  const char* basis;
};
constexpr Body kBodies[] = {
    {"5mm", "d50 = 5 mm", "", "", 0.005,
     "the seed scene at d50 = 5 mm (2,600 grains, its defaults, a constant wall), over the packings "
     "of seeds 1-3: K(v) = K0 + a v^p per packing on the local damping's ladder of wall speeds, with "
     "K0 shared by the contact dashpot's ladder (bench/accuracy/joint_limit.py, "
     "docs/benchmarks_accuracy_joint_limit.csv, docs/performance.md)"},
    {"2mm", "d50 = 2 mm", "d50_2mm", "at_d50_2mm", 0.002,
     "the seed scene at d50 = 2 mm (15,600 grains, the d50_2mm preset's defaults, a constant wall), "
     "over the packings of seeds 1-2: K(v) = K0 + a v^p per packing on the local damping's ladder of "
     "wall speeds, with K0 shared by the contact dashpot's ladder (bench/accuracy/joint_limit.py, "
     "docs/benchmarks_accuracy_joint_limit.csv, docs/performance.md)"}};

// The measured job of a body, flattened.
json measured_job(const Body& b) {
  json j = {{"scene", "earth_pressure"}, {"params", json::object()}};
  if (*b.grain_preset) j["params"]["preset"] = b.grain_preset;
  return normalize_job(j).flatten();
}

// The fields in which the job differs from body b's measured scene (see k_error.h).
std::vector<std::string> differences(const json& job, const Body& b) {
  const json ref = measured_job(b);
  const json mine = job.flatten();
  const bool measured_damping = damping_preset(job) != nullptr;
  auto ignored = [&](const std::string& ptr) {
    for (const char* p : {"/params/wall_velocity", "/params/seed", "/params/preset", "/numerics/threads",
                          "/numerics/preset", "/numerics/reuse_packing", "/numerics/dt_safety",
                          "/params/u_over_h_end", "/output/", "/priority", "/version"})
      if (ptr.rfind(p, 0) == 0) return true;
    return measured_damping && (ptr == "/numerics/damping" || ptr == "/numerics/contact_damping");
  };
  std::vector<std::string> out;
  for (auto it = ref.begin(); it != ref.end(); ++it) {
    if (ignored(it.key())) continue;
    auto m = mine.find(it.key());
    if (m == mine.end() || *m != it.value()) out.push_back(it.key());
  }
  for (auto it = mine.begin(); it != mine.end(); ++it)
    if (!ignored(it.key()) && !ref.contains(it.key())) out.push_back(it.key());
  if (job["numerics"]["dt_safety"].get<double>() > 1.0) out.push_back("/numerics/dt_safety (above 1)");
  if (job["params"]["u_over_h_end"].get<double>() < 0.15) out.push_back("/params/u_over_h_end (below 0.15)");
  return out;
}

constexpr const char* kFormula =
    "quasi_static = K / (1 + b); interval_95 = quasi_static * (1 -/+ 1.96 sqrt(s^2 + u_b^2 + u_0^2)): b "
    "the median over the packings of the wall speed's bias, u_b half the range of their biases "
    "over 1 + b, s the packings' relative standard deviation of K0, u_0 the median relative "
    "uncertainty of a packing's K0 (api/k_error.h)";

}  // namespace

json k_error(const json& job, double K_max, double K_residual) {
  static const auto limit = csv_rows(kAccuracyLimitCsv);
  if (job.value("scene", "") != "earth_pressure")
    return {{"basis", kBodies[0].basis}, {"applies", false}, {"why", "no measured error for this scene"}};
  // the body the job is (its fields all those of a measured scene), else the one of its grain
  // size (or 5 mm) for the differences
  const Body* body = nullptr;
  std::vector<std::string> diff;
  for (const Body& b : kBodies)
    if (differences(job, b).empty()) body = &b;
  if (!body) {
    const double d50 = job["params"]["d50"];
    const Body& near = std::abs(d50 - kBodies[1].d50) < 1e-12 ? kBodies[1] : kBodies[0];
    diff = differences(job, near);
    body = &near;
  }
  json out = {{"basis", body->basis}};
  if (!diff.empty()) {
    out["applies"] = false;
    std::string why = "no measured error for this setting: it differs from the measured scene in";
    for (std::size_t k = 0; k < diff.size(); ++k) why += (k ? ", " : " ") + diff[k];
    out["why"] = why;
    return out;
  }
  const double v = job["params"]["wall_velocity"];
  // a preset's wall speed and damping: its runs measured the bias directly
  const AccuracyPreset* damped = damping_preset(job);
  std::string preset;
  for (const AccuracyPreset& a : accuracy_presets())
    if (std::abs(a.wall_velocity - v) <= 1e-12 * v && a.damping == damped->damping &&
        a.contact_damping == damped->contact_damping)
      preset = a.name;
  // the fitted K(v) is the paper's damping's ladder: another damping has its preset's speed only
  const AccuracyPreset& paper = accuracy_preset("default");
  if (preset.empty() && (damped->damping != paper.damping || damped->contact_damping != paper.contact_damping)) {
    out["applies"] = false;
    out["why"] = "no measured error for this setting: with the " + std::string(damped->name) +
                 " preset's damping only its wall speed is measured";
    return out;
  }
  const bool paper_damping = damped->damping == paper.damping && damped->contact_damping == paper.contact_damping;
  out["applies"] = true;
  out["d50_m"] = body->d50;
  out["wall_velocity_m_s"] = v;
  out["interval_formula"] = kFormula;
  bool extrapolated = false, from_runs = false, any = false;
  for (const char* metric : {"K_max", "K_residual"}) {
    const double x = std::string(metric) == "K_max" ? K_max : K_residual;
    std::vector<double> bias;
    // at a preset's speed: its runs against each packing's K0, as GET /scenes states them
    const json* measured = nullptr;
    if (!preset.empty()) {
      const json& err = accuracy_preset(preset).error;
      const json& lim = (*body->preset_key ? err.at(body->preset_key) : err).at("against_limit");
      const auto it = lim.find(std::string(metric) + "_pct_per_packing");
      if (it != lim.end() && it->is_array() && !it->empty()) measured = &*it;
    }
    if (measured)
      for (const json& e : *measured) bias.push_back(e.get<double>() / 100);
    from_runs = from_runs || measured;
    double scatter = std::nan("");
    std::vector<double> k0_unc;  // each determined K0's relative uncertainty
    for (const Row& r : limit) {  // the body's packings in the joint fit
      if (r.at("metric") != metric || r.at("form") != "joint" || r.at("body") != body->name) continue;
      if (r.at("seed") == "scatter") { scatter = num(r, "scatter_std_pct") / 100; continue; }
      if (r.at("limit_determined") == "yes" && num(r, "K0") > 0)
        k0_unc.push_back(num(r, "K0_unc") / num(r, "K0"));
      // the fitted K(v) is the paper's damping's: another damping has its preset's runs or nothing
      if (measured || !paper_damping || r.at("limit_determined") != "yes") continue;
      const double K0 = num(r, "K0"), a = num(r, "coef_a"), p = num(r, "exponent_p");
      if (!(K0 > 0) || !std::isfinite(a) || !std::isfinite(p)) continue;
      extrapolated = extrapolated || v > num(r, "v_fit_max") * (1 + 1e-9);
      bias.push_back(a * std::pow(v, p) / K0);
    }
    if (bias.empty() || !std::isfinite(scatter) || k0_unc.empty()) continue;
    const double b = median(bias);
    const double lo = *std::min_element(bias.begin(), bias.end());
    const double hi = *std::max_element(bias.begin(), bias.end());
    const double u_b = 0.5 * (hi - lo) / (1 + b);
    const double u_0 = median(k0_unc);  // the bias is measured against a K0 known to this
    const double u = std::sqrt(scatter * scatter + u_b * u_b + u_0 * u_0);
    json m = {{"bias_pct", round1(100 * b)}, {"bias_pct_range", {round1(100 * lo), round1(100 * hi)}},
              {"packing_scatter_pct", round1(100 * scatter)}, {"packings", bias.size()},
              {"limit_uncertainty_pct", round1(100 * u_0)},
              {"relative_uncertainty_pct", round1(100 * u)}};
    if (std::isfinite(x)) {
      const double qs = x / (1 + b);
      m["value"] = x;
      m["quasi_static"] = qs;
      m["interval_95"] = {qs * std::max(0.0, 1 - 1.96 * u), qs * (1 + 1.96 * u)};
    } else {
      m["value"] = nullptr;
    }
    out[metric] = m;
    any = true;
  }
  if (!any) {  // the tables hold no determined limit for this setting at this grain size
    json no = {{"basis", body->basis}, {"applies", false}};
    no["why"] = std::string("no measured error for this setting: the tables hold no determined quasi-static "
                            "limit for it at ") + body->label +
                " (docs/performance.md, The limit from both dampings)";
    return no;
  }
  out["bias_from"] = from_runs ? "measured: the " + preset + " preset's runs against each packing's K0"
                     : extrapolated ? std::string("the fitted K(v), extrapolated above its fastest fitted wall speed")
                                    : std::string("the fitted K(v)");
  return out;
}

std::pair<double, double> averaged_peak(const std::vector<double>& u, const std::vector<double>& K,
                                        double w) {
  const double nan = std::nan("");
  const std::size_t n = std::min(u.size(), K.size());
  if (n < 2) return {nan, nan};
  constexpr double kEps = 1e-12;  // as sweep.py's comparisons
  std::vector<double> cs(n + 1, 0.0);  // prefix sums of K
  for (std::size_t i = 0; i < n; ++i) cs[i + 1] = cs[i] + K[i];
  double best = -INFINITY, at = nan;
  std::size_t lo = 0, hi = 0;  // the window [lo, hi) of sample i, both moving forward with u
  for (std::size_t i = 0; i < n; ++i) {
    while (lo < n && u[lo] < u[i] - 0.5 * w - kEps) ++lo;
    while (hi < n && u[hi] <= u[i] + 0.5 * w + kEps) ++hi;
    if (u[i] < u[0] + 0.5 * w - kEps || u[i] > u[n - 1] - 0.5 * w + kEps) continue;
    const double avg = (cs[hi] - cs[lo]) / static_cast<double>(std::max<std::size_t>(1, hi - lo));
    if (avg > best) best = avg, at = u[i];
  }
  if (!std::isfinite(best)) return {nan, nan};
  return {best, at};
}

}  // namespace api
