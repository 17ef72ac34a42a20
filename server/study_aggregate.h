// study_aggregate.h: a study's table and aggregates, as pure functions of its members' varied
// values, states, summaries and K(u/h) curves (the daemon reads those from the store and from
// each member's series.json; tests pass synthetic ones).
//
// The table has one row per member: its index, job id and state, its varied values, then every
// number of its summary (nested objects flattened with dotted names, "loading.push_time_s").
// The aggregates group the members that differ only in the replicas' pointer (their seed): per
// group, the n, mean, standard deviation and 95% confidence interval of the mean of each summary
// number over the group's succeeded members, and the same per point of their K(u/h) curves on a
// common u/h grid.
//
// Threads: pure functions, callable from any thread.
#pragma once
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace server::study {

// The two-sided 95% point of Student's t distribution with `dof` >= 1 degrees of freedom: the t
// with P(|T| < t) = 0.95 (12.706 for dof 1, 2.228 for 10, towards 1.960).
double t975(int dof);

// n, mean, sample standard deviation and the 95% confidence interval of the mean of a sample.
// Without values the mean is absent; with one, the standard deviation and interval are.
struct Stats {
  size_t n = 0;
  std::optional<double> mean, sd, ci_lo, ci_hi;
};
Stats describe(const std::vector<double>& x);
nlohmann::json to_json(const Stats& s);  // {"n", "mean", "sd", "ci95_lo", "ci95_hi"}, null where absent

// The finite numbers of a summary object, flattened: {"a": {"b": 1}} gives ("a.b", 1). Booleans,
// strings, arrays and nulls are left out. In key order.
std::vector<std::pair<std::string, double>> flatten_numbers(const nlohmann::json& summary);

// The unit of a flattened summary number where it is known ("" otherwise): "-" for the
// dimensionless ones (K, u/h, void ratio, inertial number), "s", "m", "m/s", "J", "1" for counts.
std::string summary_unit(const std::string& name);

// A curve y(x) with strictly increasing x.
struct Curve {
  std::vector<double> x, y;
};
// The rows of a series as a curve: rows whose x is below an earlier row's are left out, and of
// rows with the same x the last is kept (the settling rows at u/h = 0 before the push).
Curve monotone_curve(const std::vector<double>& x, const std::vector<double>& y);
// Linear interpolation; x is clamped to the curve's range. Precondition: c.x not empty.
double interpolate(const Curve& c, double x);

// The curves interpolated onto `points` (>= 2) evenly spaced x over the range that all of them
// cover, with the statistics of the curves' values at each x. Empty x when there is no curve,
// one has fewer than two points, or they share no range.
struct CurveStats {
  size_t n = 0;  // curves
  std::vector<double> x;
  std::vector<Stats> at;  // one per x
};
CurveStats aggregate_curves(const std::vector<Curve>& curves, int points);
// {"n", "u_over_h": [...], "mean": [...], "sd": [...], "ci95_lo": [...], "ci95_hi": [...]}
// (null entries where a statistic is absent); null when x is empty.
nlohmann::json to_json(const CurveStats& c);

struct MemberData {
  int index = 0;
  std::string job_id;
  std::string state;                       // the job's state ("" when the job is gone)
  nlohmann::json varied = nlohmann::json::object();  // pointer -> value
  nlohmann::json summary;                  // null until the job ends
  std::optional<Curve> curve;              // K(u/h) of a succeeded member, when it has one
};

struct TableColumn {
  std::string name;  // "member", "job_id", "state", a varied pointer, or a summary name
  std::string unit;  // "" when unknown
  std::string kind;  // "member", "varied" or "summary"
};
struct Table {
  std::vector<TableColumn> columns;
  std::vector<std::vector<nlohmann::json>> rows;  // one per member, a cell per column (null: none)
  // {"columns": [{"name", "unit", "kind"}], "rows": [[...], ...]}
  nlohmann::json to_json() const;
};

// The summary columns lead with these, in this order, where a member has them; the rest follow
// in key order.
const std::vector<std::string>& leading_summary_columns();

// `varied_units`: the unit of each varied pointer where the job schema gives one.
Table build_table(const std::vector<std::string>& varied,
                  const std::map<std::string, std::string>& varied_units,
                  const std::vector<MemberData>& members);

// {"replica_pointer", "confidence": 0.95, "groups": [{"varied": {...} (without the replicas'
// pointer), "members": [indices], "succeeded": n, "values": {name: Stats}, "K_curve": CurveStats
// or null, "K_error": the error bar of the group's mean K_max and K_residual or null}]}: the groups
// in order of their first member; each summary number over the group's succeeded members that
// have it. K_error: {"K_max": {"n", "of" (the value whose mean it is: K_max_averaged where the summaries have it), "bias_pct", "quasi_static_mean", "interval_95": [lo, hi] or
// null}, "K_residual": {...}, "formula"} where the members' setting has a measured error
// (their summaries' K_error, api/k_error.h), else null.
nlohmann::json aggregate(const std::vector<std::string>& varied, const std::string& replica_pointer,
                         const std::vector<MemberData>& members, int curve_points);

}  // namespace server::study
