// median.h: the median of a few numbers, as the accuracy tables' statistics take it over the
// packings (api/job_schema.cc: the presets' errors; api/k_error.cc: a job's bias and the limit's
// uncertainty), the same rule as numpy.median of bench/accuracy.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

namespace api {

// The middle value of v, or the mean of the two middle values for an even count; NaN for none.
inline double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace api
