// k_error.h: what is known of the error of an earth-pressure job's K (the summary's "K_error",
// also root attributes of result.h5): the bias of its wall speed against the quasi-static limit,
// measured per packing, and the scatter of K between packings, both from the published
// benchmark tables (docs/benchmarks_accuracy_joint_limit.csv, written by bench/accuracy/joint_limit.py and
// embedded at build time).
//
// The limit: per packing, K(v) = K0 + a v^p over the paper's damping's ladder of wall speeds v and
// K0 + b v^q over the contact dashpot's ladder, fitted together with one K0 per packing (p and q
// shared by the packings; docs/performance.md, "The limit from both dampings"). The bias of a wall speed v is
// b(v) = a v^p / K0: fitted where v lies in the ladder's fitted range, measured (the preset's
// runs against K0) at a preset's wall speed, extrapolated (and said so) above the range.
//
// For a job's value x: the quasi-static estimate x / (1 + b), b the median bias over the
// packings; and its 95% interval for the sand (the mean over packings), from this one packing,
//   x / (1 + b) * (1 -/+ 1.96 sqrt(s^2 + u_b^2 + u_0^2)),
// s the packings' relative standard deviation of K0, u_b half the range of the packings'
// biases over 1 + b (the bias differs from packing to packing; that difference is the part of
// the correction that is not known for a new packing), and u_0 the median relative uncertainty
// of a packing's K0 (joint_limit.py's K0_unc / K0: every bias is measured against a K0 known
// only so well). A normal spread between packings is assumed; three packings (two at 2 mm)
// measure s only roughly, and the interval says no more than that: at 2 mm the two packings'
// K0 differ by less than their own uncertainty, so there u_0 is most of the interval.
//
// The tables cover two scenes: the seed scene at d50 = 5 mm with its defaults and at d50 = 2 mm
// with the d50_2mm grain-size preset's (the "body" of the limit table's rows), under a constant
// wall speed, with any seed and a time-step safety factor up to 1 (the time step's effect is
// below the scatter there); with the paper's damping at any wall speed, with another preset's
// damping (the accurate preset's contact dashpot) at that preset's wall speed only. Any other
// job gets "applies": false with the fields that differ.
#pragma once
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace api {

// The u/h window over which the benchmark averages K before taking its peak (bench/accuracy/
// sweep.py --k-window): the K_max of the tables, and so the K_max that K_error judges.
constexpr double kKMaxWindow = 0.005;

// The benchmark's K_max of a series (bench/accuracy/sweep.py, averaged_peak): the largest
// Kavg(u_i) = mean of the K_j with |u_j - u_i| <= w/2, taken only at samples u_i whose whole
// window lies inside the series (u_0 + w/2 <= u_i <= u_end - w/2); u ascending. Returns
// (Kavg, u_i) at that peak, or (NaN, NaN) when no sample qualifies. A spike of a few samples
// (the raw K_max of a push often lies in its first steps) counts only as its share of a window.
std::pair<double, double> averaged_peak(const std::vector<double>& u, const std::vector<double>& K,
                                        double w = kKMaxWindow);

// `job`: normalised (job_schema.h); K_max the benchmark's (averaged_peak: the summary's
// K_max_averaged) and K_residual as the summary has it (NaN when the summary has none).
nlohmann::json k_error(const nlohmann::json& job, double K_max, double K_residual);

}  // namespace api
