// analysis_shear.cc: shear-zone tracking on an omega^c window field (see analysis_shear.h).
#include "core/analysis_shear.h"

#include <algorithm>
#include <cmath>

namespace dem {
namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

double node_abs(const Grid& g, int i, int j) {
  if (i < 0 || j < 0 || i >= g.nx || j >= g.ny) return 0;
  return g.count(i, j) > 0 ? std::fabs(g.at(i, j)) : 0.0;
}

// Least-squares slope dy/ds of points (s_k, y_k), k in [a, b).
double ls_slope(const std::vector<double>& s, const std::vector<double>& y, int a, int b) {
  const int n = b - a;
  if (n < 2) return 0;
  double ms = 0, my = 0;
  for (int k = a; k < b; ++k) {
    ms += s[k];
    my += y[k];
  }
  ms /= n;
  my /= n;
  double sxx = 0, sxy = 0;
  for (int k = a; k < b; ++k) {
    sxx += (s[k] - ms) * (s[k] - ms);
    sxy += (s[k] - ms) * (y[k] - my);
  }
  return sxx > 0 ? sxy / sxx : 0;
}

// Distance along the unit direction (ux, uy) from (x, y) to the first point where the sampled
// |omega^c| falls to the threshold (linear interpolation between samples); -1 if none within dmax.
double crossing(const Grid& g, double x, double y, double ux, double uy, double thr, double step,
                double dmax) {
  double prev = sample_abs(g, x, y);
  if (prev <= thr) return 0;
  for (double d = step; d <= dmax; d += step) {
    const double v = sample_abs(g, x + d * ux, y + d * uy);
    if (v <= thr) return d - step + step * (prev - thr) / (prev - v);
    prev = v;
  }
  return -1;
}

double width_across(const Grid& g, double x, double y, double nx, double ny, double thr,
                    double step, double dmax) {
  const double a = crossing(g, x, y, nx, ny, thr, step, dmax);
  const double b = crossing(g, x, y, -nx, -ny, thr, step, dmax);
  if (a <= 0 || b <= 0) return -1;
  return a + b;
}

struct Run {
  int j0, j1;  // inclusive node range
  double yc;   // weighted centroid [m]
};

std::vector<Run> column_runs(const Grid& g, int i, double thr, int& bottom_valid,
                             int& top_valid) {
  std::vector<Run> runs;
  top_valid = -1;
  bottom_valid = g.ny;
  for (int j = 0; j < g.ny; ++j)
    if (g.count(i, j) > 0) {
      top_valid = j;
      bottom_valid = std::min(bottom_valid, j);
    }
  int j = 0;
  while (j < g.ny) {
    if (node_abs(g, i, j) <= thr) {
      ++j;
      continue;
    }
    Run r{j, j, 0};
    double sw = 0, swy = 0;
    while (j < g.ny && node_abs(g, i, j) > thr) {
      const double w = node_abs(g, i, j) - thr;
      sw += w;
      swy += w * g.y(j);
      r.j1 = j++;
    }
    r.yc = swy / sw;
    runs.push_back(r);
  }
  return runs;
}

}  // namespace

int count_in_shear(const Frame& f, double threshold_deg) {
  int n = 0;
  for (double w : f.omega_deg)
    if (std::fabs(w) > threshold_deg) ++n;
  return n;
}

double sample_abs(const Grid& g, double x, double y) {
  if (g.nx == 0 || g.ny == 0) return 0;
  const double fx = (x - g.origin_x) / g.spacing_x, fy = (y - g.origin_y) / g.spacing_y;
  if (fx < 0 || fy < 0 || fx > g.nx - 1 || fy > g.ny - 1) return 0;
  const int i = std::min(static_cast<int>(fx), std::max(g.nx - 2, 0));
  const int j = std::min(static_cast<int>(fy), std::max(g.ny - 2, 0));
  const double tx = fx - i, ty = fy - j;
  return (1 - tx) * (1 - ty) * node_abs(g, i, j) + tx * (1 - ty) * node_abs(g, i + 1, j) +
         (1 - tx) * ty * node_abs(g, i, j + 1) + tx * ty * node_abs(g, i + 1, j + 1);
}

CurvedZone find_curved_zone(const Grid& g, const ShearZoneParams& p) {
  CurvedZone z;
  if (g.nx < 2 || g.ny < 2) return z;
  const double thr = p.threshold_deg;
  const double gate = p.gate > 0 ? p.gate : std::max(g.window_y, 3 * g.spacing_y);
  // columns ordered away from the wall, on the body's side only
  std::vector<int> cols;
  for (int k = 0; k < g.nx; ++k) {
    const int i = p.side > 0 ? k : g.nx - 1 - k;
    if ((g.x(i) - p.wall_x) * p.side > 0) cols.push_back(i);
  }
  std::vector<double> s;  // distance from the wall of each point
  int misses = 0;
  for (int i : cols) {
    int top = -1, bottom = 0;
    const std::vector<Run> runs = column_runs(g, i, thr, bottom, top);
    const double si = (g.x(i) - p.wall_x) * p.side;
    double ypred;
    if (z.x.empty()) {
      ypred = p.bottom_y;
    } else {
      const int n = static_cast<int>(s.size()), a = std::max(0, n - 5);
      const double slope = n >= 2 ? ls_slope(s, z.y, a, n) : 1.0;  // start guess: 45 deg
      ypred = z.y.back() + slope * (si - s.back());
    }
    const Run* best = nullptr;
    for (const Run& r : runs)
      if (!best || std::fabs(r.yc - ypred) < std::fabs(best->yc - ypred)) best = &r;
    const bool first = z.x.empty();
    if (!best || (!first && std::fabs(best->yc - ypred) > gate)) {
      if (!first && ++misses > p.max_misses) break;
      continue;
    }
    misses = 0;
    z.x.push_back(g.x(i));
    z.y.push_back(best->yc);
    s.push_back(si);
    z.clipped.push_back(best->j1 >= top || best->j0 <= bottom);
    if (best->j1 >= top) {
      z.reaches_surface = true;
      break;
    }
  }
  const int n = static_cast<int>(z.x.size());
  z.found = n >= 3;
  if (!z.found) return z;
  // inclinations from the unclipped points (all points if fewer than 3 are unclipped)
  std::vector<double> si, yi;
  for (int k = 0; k < n; ++k)
    if (!z.clipped[k]) {
      si.push_back(s[k]);
      yi.push_back(z.y[k]);
    }
  if (si.size() < 3) {
    si = s;
    yi = z.y;
  }
  const int ni = static_cast<int>(si.size());
  z.chord_inclination_deg = std::atan2(yi.back() - yi.front(), si.back() - si.front()) * kDeg;
  z.fit_inclination_deg = std::atan(ls_slope(si, yi, 0, ni)) * kDeg;
  double acc = 0;
  for (int k = 0; k + 1 < ni; ++k) acc += std::atan2(yi[k + 1] - yi[k], si[k + 1] - si[k]);
  z.mean_local_inclination_deg = acc / (ni - 1) * kDeg;
  // thickness over the middle part, perpendicular to the local tangent
  std::vector<double> arc(n, 0.0);
  for (int k = 1; k < n; ++k) arc[k] = arc[k - 1] + std::hypot(s[k] - s[k - 1], z.y[k] - z.y[k - 1]);
  const double L = arc.back();
  const double step = 0.25 * std::min(g.spacing_x, g.spacing_y);
  const double dmax = std::hypot(g.nx * g.spacing_x, g.ny * g.spacing_y);
  std::vector<double> widths;
  for (int k = 0; k < n; ++k) {
    if (arc[k] < p.middle_from * L || arc[k] > p.middle_to * L) continue;
    const int a = std::max(0, k - 2), b = std::min(n, k + 3);
    const double slope = ls_slope(s, z.y, a, b);
    const double tl = std::hypot(1.0, slope);
    const double tx = p.side / tl, ty = slope / tl;  // tangent in x-y
    const double w = width_across(g, z.x[k], z.y[k], -ty, tx, thr, step, dmax);
    if (w > 0) widths.push_back(w);
  }
  z.thickness_samples = static_cast<int>(widths.size());
  if (!widths.empty()) {
    double sum = 0;
    for (double w : widths) sum += w;
    z.thickness = sum / widths.size();
    std::sort(widths.begin(), widths.end());
    const std::size_t m = widths.size();
    z.thickness_median = m % 2 ? widths[m / 2] : 0.5 * (widths[m / 2 - 1] + widths[m / 2]);
  }
  return z;
}

RadialZone find_radial_zone(const Grid& g, const ShearZoneParams& p) {
  RadialZone z;
  if (g.nx < 2 || g.ny < 2) return z;
  const double thr = p.threshold_deg;
  const double step = 0.25 * std::min(g.spacing_x, g.spacing_y);
  const double smax = std::hypot(g.nx * g.spacing_x + g.window_x, g.ny * g.spacing_y + g.window_y);
  const double allowance = 1.5 * std::max(g.window_x, g.spacing_x);
  const double min_len = p.min_radial_length > 0 ? p.min_radial_length : 3 * g.window_x;
  std::vector<double> psis, lens, starts;
  for (double psi = p.psi_min_deg; psi <= p.psi_max_deg + 1e-9; psi += 0.5) {
    const double ux = p.side * std::sin(psi / kDeg), uy = -std::cos(psi / kDeg);
    double start = -1, len = 0;
    for (double d = 0; d <= smax; d += step) {
      const bool in = sample_abs(g, p.wall_x + d * ux, p.wall_top_y + d * uy) > thr;
      if (start < 0) {
        if (in) start = d;
        else if (d > allowance) break;
      } else if (!in) {
        break;
      } else {
        len = d - start;
      }
    }
    psis.push_back(psi);
    lens.push_back(start >= 0 ? len : 0);
    starts.push_back(start);
  }
  double best = 0;
  for (double l : lens) best = std::max(best, l);
  if (best < min_len) return z;
  double sp = 0, sl = 0, ss = 0;
  int m = 0;
  for (std::size_t k = 0; k < psis.size(); ++k)
    if (lens[k] >= 0.95 * best) {
      sp += psis[k];
      sl += lens[k];
      ss += starts[k];
      ++m;
    }
  z.found = true;
  z.inclination_to_vertical_deg = sp / m;
  z.length = sl / m;
  const double psi = z.inclination_to_vertical_deg / kDeg;
  const double ux = p.side * std::sin(psi), uy = -std::cos(psi);
  const double mid = ss / m + 0.5 * z.length;
  const double w = width_across(g, p.wall_x + mid * ux, p.wall_top_y + mid * uy, -uy, ux, thr,
                                step, smax);
  z.thickness = w > 0 ? w : 0;
  return z;
}

ShearZones find_shear_zones(const Grid& omega_c, const ShearZoneParams& p) {
  ShearZones zs;
  zs.curved = find_curved_zone(omega_c, p);
  zs.radial = find_radial_zone(omega_c, p);
  return zs;
}

}  // namespace dem
