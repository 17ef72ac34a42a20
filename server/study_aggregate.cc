// study_aggregate.cc: see study_aggregate.h.
#include "server/study_aggregate.h"

#include <algorithm>
#include <cmath>

namespace server::study {

using nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;

// P(|T| < t) for Student's t with integer dof, in closed form (Abramowitz & Stegun, Handbook of
// Mathematical Functions, 26.7.3 and 26.7.4), with theta = atan(t / sqrt(dof)), c = cos(theta):
//   dof odd:  A = (2/pi) [theta + sin(theta) (c + 2/3 c^3 + (2*4)/(3*5) c^5 + ... to c^(dof-2))]
//             (A = 2 theta / pi for dof = 1)
//   dof even: A = sin(theta) [1 + 1/2 c^2 + (1*3)/(2*4) c^4 + ... to c^(dof-2)]
double t_two_sided(double t, int dof) {
  const double theta = std::atan(t / std::sqrt(static_cast<double>(dof)));
  const double s = std::sin(theta), c = std::cos(theta), c2 = c * c;
  if (dof % 2 == 1) {
    double sum = 0, term = c;
    for (int k = 1; 2 * k - 1 <= dof - 2; ++k) {
      sum += term;
      term *= c2 * (2.0 * k) / (2.0 * k + 1.0);
    }
    return 2.0 / kPi * (theta + s * sum);
  }
  double sum = 0, term = 1;
  for (int k = 0; 2 * k <= dof - 2; ++k) {
    sum += term;
    term *= c2 * (2.0 * k + 1.0) / (2.0 * k + 2.0);
  }
  return s * sum;
}

json opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

}  // namespace

double t975(int dof) {
  if (dof < 1) return std::nan("");
  // A(t) grows from 0 to 1 with t: bisection to double precision (the root is below 13 for
  // every dof >= 1)
  double lo = 0, hi = 16;
  for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (t_two_sided(mid, dof) < 0.95 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The mean, the sample standard deviation s = sqrt(sum (x_i - mean)^2 / (n - 1)), and the 95%
// confidence interval of the mean, mean -/+ t975(n - 1) s / sqrt(n) (Student's t interval; NIST/
// SEMATECH e-Handbook of Statistical Methods, 7.2.2.1). n = 1 has neither s nor an interval.
Stats describe(const std::vector<double>& x) {
  Stats st;
  st.n = x.size();
  if (x.empty()) return st;
  double sum = 0;
  for (double v : x) sum += v;
  const double mean = sum / static_cast<double>(x.size());
  st.mean = mean;
  if (x.size() < 2) return st;
  double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  const double n = static_cast<double>(x.size());
  const double sd = std::sqrt(ss / (n - 1));
  const double half = t975(static_cast<int>(x.size()) - 1) * sd / std::sqrt(n);
  st.sd = sd;
  st.ci_lo = mean - half;
  st.ci_hi = mean + half;
  return st;
}

json to_json(const Stats& s) {
  return {{"n", s.n}, {"mean", opt(s.mean)}, {"sd", opt(s.sd)}, {"ci95_lo", opt(s.ci_lo)},
          {"ci95_hi", opt(s.ci_hi)}};
}

namespace {
void flatten_into(const json& j, const std::string& prefix,
                  std::vector<std::pair<std::string, double>>* out) {
  for (const auto& [k, v] : j.items()) {
    const std::string name = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) flatten_into(v, name, out);
    else if (v.is_number() && std::isfinite(v.get<double>())) out->emplace_back(name, v.get<double>());
  }
}

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}
}  // namespace

std::vector<std::pair<std::string, double>> flatten_numbers(const json& summary) {
  std::vector<std::pair<std::string, double>> out;
  if (summary.is_object()) flatten_into(summary, "", &out);
  return out;
}

std::string summary_unit(const std::string& name) {
  static const std::map<std::string, std::string> known = {
      {"K_max", "-"}, {"K_residual", "-"}, {"u_over_h_at_K_max", "-"}, {"e0", "-"},
      {"inertial_number", "-"}, {"analysis_output_fraction", "-"}, {"contacts_start", "1"},
      {"contacts_end", "1"}, {"steps", "1"}, {"particles", "1"}, {"frames", "1"},
      {"threads", "1"}, {"particle_steps_per_s", "1/s"}, {"settle.unbalanced", "-"},
      {"settle.coordination", "-"}, {"settle.e0_3d", "-"}, {"settle.e0_2d", "-"},
      {"settle.contacts", "1"}, {"settle.grains", "1"}, {"settle.grains_removed_above_h", "1"},
      {"settle.steps", "1"}, {"loading.mean_speed_ratio", "-"}, {"loading.holds", "1"},
      {"loading.holds_out_of_balance", "1"}};
  if (auto it = known.find(name); it != known.end()) return it->second;
  if (name.rfind("timing_s.", 0) == 0) return "s";
  if (name.rfind("thread_choice.", 0) == 0) return "1";
  if (ends_with(name, "_m_s")) return "m/s";
  if (ends_with(name, "_J")) return "J";
  if (ends_with(name, "_m")) return "m";
  if (ends_with(name, "_s")) return "s";
  return "";
}

Curve monotone_curve(const std::vector<double>& x, const std::vector<double>& y) {
  Curve c;
  const size_t n = std::min(x.size(), y.size());
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i])) continue;
    if (!c.x.empty() && x[i] < c.x.back()) continue;
    if (!c.x.empty() && x[i] == c.x.back()) {
      c.y.back() = y[i];
      continue;
    }
    c.x.push_back(x[i]);
    c.y.push_back(y[i]);
  }
  return c;
}

double interpolate(const Curve& c, double x) {
  if (x <= c.x.front()) return c.y.front();
  if (x >= c.x.back()) return c.y.back();
  const size_t hi = static_cast<size_t>(std::upper_bound(c.x.begin(), c.x.end(), x) - c.x.begin());
  const size_t lo = hi - 1;
  const double f = (x - c.x[lo]) / (c.x[hi] - c.x[lo]);
  return c.y[lo] + f * (c.y[hi] - c.y[lo]);
}

CurveStats aggregate_curves(const std::vector<Curve>& curves, int points) {
  CurveStats out;
  out.n = curves.size();
  if (curves.empty() || points < 2) return out;
  double lo = -INFINITY, hi = INFINITY;
  for (const Curve& c : curves) {
    if (c.x.size() < 2) return out;
    lo = std::max(lo, c.x.front());
    hi = std::min(hi, c.x.back());
  }
  if (!(hi > lo)) return out;
  std::vector<double> at(curves.size());
  for (int i = 0; i < points; ++i) {
    // the last point is hi itself, not lo + (points - 1) * step rounded past it
    const double x = i == points - 1 ? hi : lo + (hi - lo) * i / (points - 1);
    for (size_t k = 0; k < curves.size(); ++k) at[k] = interpolate(curves[k], x);
    out.x.push_back(x);
    out.at.push_back(describe(at));
  }
  return out;
}

json to_json(const CurveStats& c) {
  if (c.x.empty()) return nullptr;
  json mean = json::array(), sd = json::array(), lo = json::array(), hi = json::array();
  for (const Stats& s : c.at) {
    mean.push_back(opt(s.mean));
    sd.push_back(opt(s.sd));
    lo.push_back(opt(s.ci_lo));
    hi.push_back(opt(s.ci_hi));
  }
  return {{"n", c.n}, {"u_over_h", c.x}, {"mean", mean}, {"sd", sd}, {"ci95_lo", lo}, {"ci95_hi", hi}};
}

json Table::to_json() const {
  json cols = json::array();
  for (const auto& c : columns)
    cols.push_back({{"name", c.name}, {"unit", c.unit.empty() ? json(nullptr) : json(c.unit)}, {"kind", c.kind}});
  json r = json::array();
  for (const auto& row : rows) r.push_back(row);
  return {{"columns", cols}, {"rows", r}};
}

const std::vector<std::string>& leading_summary_columns() {
  static const std::vector<std::string> lead = {"K_max", "K_residual", "u_over_h_at_K_max", "e0",
                                                "inertial_number", "contacts_start", "contacts_end"};
  return lead;
}

namespace {
// The summary names over all members: the leading ones first, then the rest in key order.
std::vector<std::string> summary_names(const std::vector<MemberData>& members) {
  std::vector<std::string> all;
  for (const auto& m : members) {
    for (const auto& [name, v] : flatten_numbers(m.summary)) all.push_back(name);
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  std::vector<std::string> out;
  for (const auto& l : leading_summary_columns()) {
    if (std::binary_search(all.begin(), all.end(), l)) out.push_back(l);
  }
  for (const auto& n : all) {
    if (std::find(out.begin(), out.end(), n) == out.end()) out.push_back(n);
  }
  return out;
}
}  // namespace

Table build_table(const std::vector<std::string>& varied,
                  const std::map<std::string, std::string>& varied_units,
                  const std::vector<MemberData>& members) {
  Table t;
  t.columns = {{"member", "", "member"}, {"job_id", "", "member"}, {"state", "", "member"}};
  for (const auto& p : varied) {
    auto u = varied_units.find(p);
    t.columns.push_back({p, u == varied_units.end() ? "" : u->second, "varied"});
  }
  const std::vector<std::string> names = summary_names(members);
  for (const auto& n : names) t.columns.push_back({n, summary_unit(n), "summary"});
  for (const auto& m : members) {
    std::vector<json> row = {m.index, m.job_id, m.state.empty() ? json(nullptr) : json(m.state)};
    for (const auto& p : varied) row.push_back(m.varied.is_object() && m.varied.contains(p) ? m.varied[p] : json(nullptr));
    std::map<std::string, double> vals;
    for (const auto& [n, v] : flatten_numbers(m.summary)) vals[n] = v;
    for (const auto& n : names) {
      auto it = vals.find(n);
      row.push_back(it == vals.end() ? json(nullptr) : json(it->second));
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

// The error bar of a group's mean K (api/k_error.h for one job): the replicas are packings of
// one setting, so their summaries' K_error give the same wall-speed bias b (median over the
// benchmark's packings) with the range of the packings' biases [b_lo, b_hi]. The quasi-static
// estimate of the sand's K is mean / (1 + b); its 95% interval combines the replicas' own
// Student-t interval of the mean, half-width w (the packing scatter as this group measured it),
// the bias's uncertainty u_b = (b_hi - b_lo) / 2 / (1 + b) and the relative uncertainty u_0 of
// the limit the bias is measured against (K_error's limit_uncertainty_pct; 0 where a summary
// has none):
//   mean / (1 + b) -/+ sqrt((w / (1 + b))^2 + (1.96 mean / (1 + b))^2 (u_b^2 + u_0^2)).
// Null when the members' setting has no measured error (K_error.applies false) or none ended.
static json mean_k_error(const std::vector<const MemberData*>& ok, const json& values) {
  const json* ke = nullptr;
  for (const MemberData* m : ok)
    if (m->summary.is_object() && m->summary.contains("K_error")) { ke = &m->summary["K_error"]; break; }
  if (!ke || !ke->is_object() || !ke->value("applies", false)) return nullptr;
  json out = {{"formula", "quasi_static_mean = mean / (1 + b); interval_95 = quasi_static_mean -/+ "
                          "sqrt((w / (1 + b))^2 + (1.96 quasi_static_mean)^2 (u_b^2 + u_0^2)), w the "
                          "half-width of the replicas' interval of the mean, u_b half the range of the "
                          "packings' biases over 1 + b, u_0 the limit's relative uncertainty "
                          "(server/study_aggregate.cc)"}};
  for (const char* metric : {"K_max", "K_residual"}) {
    // K_error judges the benchmark's K_max, the summary's K_max_averaged (api/k_error.h); a
    // summary without it (an older one) has its raw K_max judged
    const bool averaged = std::string(metric) == "K_max" && values.contains("K_max_averaged") &&
                          values["K_max_averaged"].is_object() && values["K_max_averaged"]["mean"].is_number();
    const char* of = averaged ? "K_max_averaged" : metric;
    if (!values.contains(of) || !ke->contains(metric)) continue;
    const json& v = values[of];
    const json& e = (*ke)[metric];
    if (!v.is_object() || !v["mean"].is_number() || !e.is_object() || !e["bias_pct"].is_number()) continue;
    const double b = e["bias_pct"].get<double>() / 100;
    const double mean = v["mean"].get<double>(), qs = mean / (1 + b);
    const json& range = e["bias_pct_range"];
    const double u_b = range.is_array() && range.size() == 2
                           ? 0.5 * (range[1].get<double>() - range[0].get<double>()) / 100 / (1 + b) : 0.0;
    const double u_0 = e.value("limit_uncertainty_pct", 0.0) / 100;
    json r = {{"n", v["n"]}, {"of", of}, {"bias_pct", e["bias_pct"]}, {"quasi_static_mean", qs}, {"interval_95", nullptr}};
    if (v["ci95_lo"].is_number() && v["ci95_hi"].is_number()) {
      const double w = 0.5 * (v["ci95_hi"].get<double>() - v["ci95_lo"].get<double>()) / (1 + b);
      const double half = std::sqrt(w * w + std::pow(1.96 * qs, 2) * (u_b * u_b + u_0 * u_0));
      r["interval_95"] = {qs - half, qs + half};
    }
    out[metric] = r;
  }
  return out;
}

json aggregate(const std::vector<std::string>& varied, const std::string& replica_pointer,
               const std::vector<MemberData>& members, int curve_points) {
  // the groups: members with the same values at every varied pointer but the replicas'
  std::vector<std::pair<json, std::vector<const MemberData*>>> groups;
  for (const auto& m : members) {
    json key = json::object();
    for (const auto& p : varied) {
      if (p != replica_pointer) key[p] = m.varied.is_object() && m.varied.contains(p) ? m.varied[p] : json(nullptr);
    }
    auto g = std::find_if(groups.begin(), groups.end(), [&](const auto& x) { return x.first == key; });
    if (g == groups.end()) groups.push_back({key, {&m}});
    else g->second.push_back(&m);
  }
  const std::vector<std::string> names = summary_names(members);
  json out_groups = json::array();
  for (const auto& [key, ms] : groups) {
    json idx = json::array();
    std::vector<const MemberData*> ok;
    for (const MemberData* m : ms) {
      idx.push_back(m->index);
      if (m->state == "succeeded") ok.push_back(m);
    }
    std::vector<std::map<std::string, double>> nums;
    for (const MemberData* m : ok) {
      nums.emplace_back();
      for (const auto& [name, v] : flatten_numbers(m->summary)) nums.back()[name] = v;
    }
    json values = json::object();
    for (const auto& n : names) {
      std::vector<double> x;
      for (const auto& mv : nums) {
        if (auto it = mv.find(n); it != mv.end()) x.push_back(it->second);
      }
      values[n] = to_json(describe(x));
    }
    std::vector<Curve> curves;
    for (const MemberData* m : ok) {
      if (m->curve) curves.push_back(*m->curve);
    }
    out_groups.push_back({{"varied", key}, {"members", idx}, {"succeeded", ok.size()},
                          {"values", values},
                          {"K_curve", to_json(aggregate_curves(curves, curve_points))},
                          {"K_error", mean_k_error(ok, values)}});
  }
  return {{"replica_pointer", replica_pointer.empty() ? json(nullptr) : json(replica_pointer)},
          {"confidence", 0.95}, {"groups", out_groups}};
}

}  // namespace server::study
