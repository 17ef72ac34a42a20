// analysis_shear.cc: shear-zone geometry on an omega^c window field by a scan of scored paths
// (see analysis_shear.h).
#include "core/analysis_shear.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dem {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  double med = v[m];
  if (v.size() % 2 == 0) med = 0.5 * (med + *std::max_element(v.begin(), v.begin() + m));
  return med;
}

double width_above(const std::vector<double>& P, double d0, double dd, double near, double level,
                   double* peak_out) {
  const int n = static_cast<int>(P.size());
  int kp = -1;
  for (int k = 0; k < n; ++k) {
    const double d = d0 + k * dd;
    if (std::fabs(d) > near || std::isnan(P[k])) continue;
    if (kp < 0 || P[k] > P[kp]) kp = k;
  }
  if (kp < 0) return -1;
  if (peak_out) *peak_out = P[kp];
  if (!(P[kp] > level)) return -1;
  auto edge = [&](int dir) {
    int k = kp;
    while (true) {
      const int k2 = k + dir;
      if (k2 < 0 || k2 >= n || std::isnan(P[k2])) return (k - kp) * dd;
      if (P[k2] <= level) {
        const double f = (P[k] - level) / (P[k] - P[k2]);
        return (k - kp + dir * f) * dd;
      }
      k = k2;
    }
  };
  return edge(+1) - edge(-1);
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

double node_abs(const Grid& g, int i, int j) {
  if (i < 0 || j < 0 || i >= g.nx || j >= g.ny) return 0;
  return g.count(i, j) > 0 ? std::fabs(g.at(i, j)) : 0.0;
}

// Lengths derived from the grid and the parameters.
struct Setup {
  double thr, step, lc;
  double bottom_excl, wall_excl, top_excl;
  double median = 0, noise = 0;  // of the field above the bottom strip
  double x0, y0, top_y;          // wall foot; wall top used by the radial scan
};

Setup make_setup(const Grid& g, const ShearZoneParams& p) {
  Setup s;
  s.thr = p.threshold_deg;
  s.step = 0.5 * std::min(g.spacing_x, g.spacing_y);
  const double wx = g.window_x > 0 ? g.window_x : 5 * g.spacing_x;
  const double wy = g.window_y > 0 ? g.window_y : 5 * g.spacing_y;
  s.lc = std::max(wx, g.spacing_x);
  s.bottom_excl = p.bottom_exclusion > 0 ? p.bottom_exclusion : wy;
  s.wall_excl = p.wall_exclusion > 0 ? p.wall_exclusion : wx;
  s.top_excl = p.top_exclusion > 0 ? p.top_exclusion : 2 * wx;
  s.x0 = p.wall_x;
  s.y0 = p.bottom_y;
  std::vector<double> vals;
  double top_at_wall = -std::numeric_limits<double>::infinity();
  int wall_col = -1;
  for (int k = 0; k < g.nx && wall_col < 0; ++k) {
    const int i = p.side > 0 ? k : g.nx - 1 - k;
    if ((g.x(i) - p.wall_x) * p.side <= 0) continue;
    for (int j = 0; j < g.ny; ++j)
      if (g.count(i, j) > 0) {
        wall_col = i;
        top_at_wall = std::max(top_at_wall, g.y(j) + 0.5 * wy);
      }
  }
  s.top_y = wall_col >= 0 ? std::min(p.wall_top_y, top_at_wall) : p.wall_top_y;
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      if (g.count(i, j) > 0 && g.y(j) >= p.bottom_y + s.bottom_excl) vals.push_back(g.at(i, j));
  s.median = median_of(vals);
  for (double& v : vals) v = std::fabs(v - s.median);
  s.noise = 1.4826 * median_of(vals);
  return s;
}

// A sampled path: points one `step` apart, with the unit tangent, and the field where valid.
struct Path {
  std::vector<double> x, y, tx, ty, v;  // empty when marched for its score alone
  std::vector<uint8_t> scored;
  int n = 0;                            // valid points
  double sum = 0;
  int n_scored = 0;
  double l_end = 0;  // arc length of the last point
  double mean() const { return n_scored > 0 ? sum / n_scored : 0; }
};

// Marches from (x0, y0) along the direction angle a(l) = a0 + da l (world frame, radians) until
// the path, having entered the valid part of the grid within `allowance`, leaves it again (or
// `stop` returns true). `score_ok` decides which valid points count. With kPoints false only the
// score is kept (sum, counts, l_end; the same values), for the scans over many trial paths: the
// points and their tangents (two of the four sines and cosines per step) are not computed.
template <bool kPoints = true, class Stop, class ScoreOk>
Path march(const Grid& g, double x0, double y0, double a0, double da, double step,
           double allowance, double max_len, const Stop& stop, const ScoreOk& score_ok) {
  Path P;
  bool entered = false;
  double x = x0, y = y0;
  for (double l = 0; l <= max_len; l += step) {
    double v = 0;
    const bool ok = sample_valid(g, x, y, v);
    if (!ok) {
      if (entered || l > allowance) break;
    } else {
      if (stop(x, y)) break;
      entered = true;
      P.l_end = l;
      ++P.n;
      if (kPoints) {
        const double a = a0 + da * l;
        P.x.push_back(x);
        P.y.push_back(y);
        P.tx.push_back(std::cos(a));
        P.ty.push_back(std::sin(a));
        P.v.push_back(v);
      }
      const bool sc = score_ok(x, y);
      if (kPoints) P.scored.push_back(sc);
      if (sc) {
        P.sum += v;
        ++P.n_scored;
      }
    }
    // midpoint step of the arc
    const double am = a0 + da * (l + 0.5 * step);
    x += step * std::cos(am);
    y += step * std::sin(am);
  }
  return P;
}

double significance(const Path& P, int sgn, const Setup& s) {
  if (P.n_scored == 0) return 0;
  const double L = P.n_scored * s.step;
  const double noise = std::max(s.noise, 1e-9);
  return sgn * (P.mean() - s.median) / (noise * std::sqrt(s.lc / L));
}

// Refined position (in grid steps) of the maximum of f (NaN: not admissible) at index k: the
// centroid of f - level over the contiguous run around k where f > level, level halfway between
// the maximum and the median of f. Symmetric peaks (a band of finite thickness gives a broad one)
// give their centre.
double peak_centroid(const std::vector<double>& f, int k) {
  std::vector<double> ok;
  for (double v : f)
    if (!std::isnan(v)) ok.push_back(v);
  const double level = 0.5 * (f[k] + median_of(ok));
  double sw = 0, swi = 0;
  for (int dir : {-1, +1})
    for (int i = dir > 0 ? k : k - 1; i >= 0 && i < static_cast<int>(f.size()); i += dir) {
      if (std::isnan(f[i]) || f[i] <= level) break;
      sw += f[i] - level;
      swi += (f[i] - level) * i;
    }
  return sw > 0 ? swi / sw : k;
}

struct Thickness {
  double mean_width = 0, median_width = 0, fwhm = 0, peak = 0;
  int samples = 0;
};

// Profiles of sgn * omega^c across the path (normal (-ty, tx)) at the scored points of its middle
// part, one station per grid spacing. The profiles are centred on a quadratic fitted (least
// squares, against arc length) to the stations' peak offsets within one window of the path, so
// that a path a little off the band's course does not widen the profile. The stations' profiles
// are combined by their median at each offset, so that another zone crossing a few stations
// (the radial one) neither narrows nor widens it.
Thickness thickness_across(const Grid& g, const Path& P, int sgn, const Setup& s,
                           const ShearZoneParams& p) {
  Thickness t;
  const double wx = g.window_x > 0 ? g.window_x : 5 * g.spacing_x;
  const double D = 5 * wx, dd = 0.25 * std::min(g.spacing_x, g.spacing_y);
  const int nd = 2 * static_cast<int>(std::ceil(D / dd)) + 1;
  const double d0 = -(nd / 2) * dd;
  const int every = std::max(1, static_cast<int>(std::lround(g.spacing_x / s.step)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // the stations
  std::vector<std::size_t> st;
  std::vector<double> arc;
  const int L = P.n_scored;
  int seen = 0;
  for (std::size_t k = 0; k < P.x.size(); ++k) {
    if (!P.scored[k]) continue;
    const double frac = L > 1 ? static_cast<double>(seen) / (L - 1) : 0.5;
    const bool station = (seen % every) == 0;
    ++seen;
    if (station && frac >= p.middle_from && frac <= p.middle_to) {
      st.push_back(k);
      arc.push_back(k * s.step);
    }
  }
  if (st.empty()) return t;
  auto profile = [&](std::size_t k, double shift, std::vector<double>& prof) {
    const double nx = -P.ty[k], ny = P.tx[k];
    for (int m = 0; m < nd; ++m) {
      const double d = d0 + m * dd + shift;
      double v;
      prof[m] = sample_valid(g, P.x[k] + d * nx, P.y[k] + d * ny, v) ? sgn * v : nan;
    }
  };
  std::vector<double> prof(nd);
  // peak offsets -> least-squares quadratic o(l) = c0 + c1 u + c2 u^2, u = (l - lm) / ls
  std::vector<double> ol, oo;
  for (std::size_t q = 0; q < st.size(); ++q) {
    profile(st[q], 0, prof);
    int kp = -1;
    for (int m = 0; m < nd; ++m)
      if (std::fabs(d0 + m * dd) <= wx && !std::isnan(prof[m]) && (kp < 0 || prof[m] > prof[kp])) kp = m;
    if (kp < 0) continue;
    ol.push_back(arc[q]);
    oo.push_back(d0 + kp * dd);
  }
  double c[3] = {0, 0, 0}, lm = 0, lsc = 1;
  if (ol.size() >= 5) {
    lm = 0.5 * (ol.front() + ol.back());
    lsc = std::max(0.5 * (ol.back() - ol.front()), 1e-12);
    double A[3][4] = {{0}};
    for (std::size_t q = 0; q < ol.size(); ++q) {
      const double u = (ol[q] - lm) / lsc, b[3] = {1, u, u * u};
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) A[r][k] += b[r] * b[k];
        A[r][3] += b[r] * oo[q];
      }
    }
    bool ok = true;
    for (int r = 0; r < 3 && ok; ++r) {  // Gauss-Jordan, partial pivoting
      int piv = r;
      for (int k = r + 1; k < 3; ++k)
        if (std::fabs(A[k][r]) > std::fabs(A[piv][r])) piv = k;
      if (std::fabs(A[piv][r]) < 1e-12) ok = false;
      else {
        for (int k = 0; k < 4; ++k) std::swap(A[r][k], A[piv][k]);
        for (int k = 0; k < 3; ++k)
          if (k != r) {
            const double f = A[k][r] / A[r][r];
            for (int m = 0; m < 4; ++m) A[k][m] -= f * A[r][m];
          }
      }
    }
    if (ok)
      for (int r = 0; r < 3; ++r) c[r] = A[r][3] / A[r][r];
  }
  auto centre = [&](double l) {
    const double u = (l - lm) / lsc;
    return std::clamp(c[0] + c[1] * u + c[2] * u * u, -wx, wx);
  };
  std::vector<std::vector<double>> at(nd);  // the stations' values at each offset
  std::vector<double> widths;
  const int stations = static_cast<int>(st.size());
  for (std::size_t q = 0; q < st.size(); ++q) {
    const double shift = centre(arc[q]);
    profile(st[q], shift, prof);
    for (int m = 0; m < nd; ++m)
      if (!std::isnan(prof[m])) at[m].push_back(prof[m]);
    const double w = width_above(prof, d0, dd, wx, s.thr);
    if (w > 0) widths.push_back(w);
  }
  std::vector<double> mean(nd);
  std::vector<double> far;
  for (int m = 0; m < nd; ++m) {
    mean[m] = static_cast<int>(at[m].size()) * 4 >= stations ? median_of(at[m]) : nan;
    if (!std::isnan(mean[m]) && std::fabs(d0 + m * dd) >= 0.5 * D) far.push_back(mean[m]);
  }
  const double w = width_above(mean, d0, dd, wx, s.thr, &t.peak);
  t.mean_width = w > 0 ? w : 0;
  const double base = far.empty() ? sgn * s.median : median_of(far);
  const double h = width_above(mean, d0, dd, wx, base + 0.5 * (t.peak - base));
  t.fwhm = h > 0 ? h : 0;
  t.samples = static_cast<int>(widths.size());
  t.median_width = median_of(widths);
  return t;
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

bool sample_valid(const Grid& g, double x, double y, double& v) {
  if (g.nx < 2 || g.ny < 2) return false;
  const double fx = (x - g.origin_x) / g.spacing_x, fy = (y - g.origin_y) / g.spacing_y;
  if (!(fx >= 0 && fy >= 0 && fx <= g.nx - 1 && fy <= g.ny - 1)) return false;
  const int i = std::min(static_cast<int>(fx), g.nx - 2);
  const int j = std::min(static_cast<int>(fy), g.ny - 2);
  if (g.count(i, j) <= 0 || g.count(i + 1, j) <= 0 || g.count(i, j + 1) <= 0 ||
      g.count(i + 1, j + 1) <= 0)
    return false;
  const double tx = fx - i, ty = fy - j;
  v = (1 - tx) * (1 - ty) * g.at(i, j) + tx * (1 - ty) * g.at(i + 1, j) +
      (1 - tx) * ty * g.at(i, j + 1) + tx * ty * g.at(i + 1, j + 1);
  return true;
}

namespace {
RadialZone radial_scan(const Grid& g, const ShearZoneParams& p, const CurvedZone* curved);

// The curved scan; samples within half the thickness of `radial` (when found; at least half a
// window) of its line are not scored.
CurvedZone curved_scan(const Grid& g, const ShearZoneParams& p, const RadialZone* radial) {
  CurvedZone z;
  if (g.nx < 2 || g.ny < 2) return z;
  const Setup s = make_setup(g, p);
  const int want = p.curved_sense == 0 ? 0 : (p.curved_sense * p.side > 0 ? +1 : -1);
  const double wx = g.window_x > 0 ? g.window_x : 5 * g.spacing_x;
  const double allowance = 1.5 * std::hypot(wx, g.window_y > 0 ? g.window_y : wx) + g.spacing_x;
  const double max_len = 2 * std::hypot(g.nx * g.spacing_x + wx, g.ny * g.spacing_y + wx);
  double top_valid = -std::numeric_limits<double>::infinity();
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      if (g.count(i, j) > 0) top_valid = std::max(top_valid, g.y(j));
  const double h = std::max(top_valid + 0.5 * wx - p.bottom_y, wx);
  const double tmin = 5 / kDeg, tmax = std::max(p.theta_max_deg, p.theta_min_deg) / kDeg;
  const auto no_stop = [](double, double) { return false; };
  const bool wedge = radial && radial->found;
  const double rpsi = wedge ? radial->inclination_to_vertical_deg / kDeg : 0;
  const double rux = p.side * std::sin(rpsi), ruy = -std::cos(rpsi);  // radial ray direction
  const double rmargin = wedge ? std::clamp(0.5 * radial->thickness_fwhm, 0.5 * wx, wx) : 0;
  const auto score_ok = [&](double x, double y) {
    if (!(y >= s.y0 + s.bottom_excl && std::fabs(x - s.x0) >= s.wall_excl &&
          std::hypot(x - s.x0, y - s.top_y) >= s.top_excl))
      return false;
    if (!wedge) return true;
    // distance from the radial line
    const double dx = x - s.x0, dy = y - s.top_y;
    return std::fabs(dx * ruy - dy * rux) >= rmargin;
  };
  // world direction angle of a path at inclination theta to the horizontal (side-aware)
  const auto world = [&](double theta) { return p.side > 0 ? theta : kPi - theta; };
  const auto trace = [&](double theta0, double kappa) {
    return march(g, s.x0, s.y0, world(theta0), p.side > 0 ? kappa : -kappa, s.step, allowance,
                 max_len, no_stop, score_ok);
  };
  const auto trace_score = [&](double theta0, double kappa) {
    return march<false>(g, s.x0, s.y0, world(theta0), p.side > 0 ? kappa : -kappa, s.step,
                        allowance, max_len, no_stop, score_ok);
  };
  const double min_len = 3 * wx;
  const int nt = static_cast<int>(std::floor((p.theta_max_deg - p.theta_min_deg) / p.theta_step_deg + 1e-9)) + 1;
  const int nk = std::max(1, static_cast<int>(std::floor((p.kappa_max_h - p.kappa_min_h) / p.kappa_step_h + 1e-9)) + 1);
  // scores[k][t] of the admissible paths (NaN where not admissible)
  std::vector<std::vector<double>> score(nk, std::vector<double>(nt, std::numeric_limits<double>::quiet_NaN()));
  for (int ik = 0; ik < nk; ++ik) {
    const double kappa = (p.kappa_min_h + ik * p.kappa_step_h) / h;
    for (int it = 0; it < nt; ++it) {
      const double theta0 = (p.theta_min_deg + it * p.theta_step_deg) / kDeg;
      const Path P = trace_score(theta0, kappa);
      if (P.n == 0 || P.n_scored * s.step < min_len) continue;
      const double th_end = theta0 + kappa * P.l_end;
      if (std::min(theta0, th_end) < tmin - 1e-12 || std::max(theta0, th_end) > tmax + 1e-12) continue;
      score[ik][it] = P.mean();
    }
  }
  // best path for each sign; the more significant one is kept (or the requested sign)
  struct Best { int ik = -1, it = -1; double sig = -std::numeric_limits<double>::infinity(); };
  Best best[2];
  const int signs[2] = {+1, -1};
  for (int si = 0; si < 2; ++si) {
    if (want != 0 && want != signs[si]) continue;
    double bm = -std::numeric_limits<double>::infinity();
    for (int ik = 0; ik < nk; ++ik)
      for (int it = 0; it < nt; ++it)
        if (!std::isnan(score[ik][it]) && signs[si] * score[ik][it] > bm) {
          bm = signs[si] * score[ik][it];
          best[si].ik = ik;
          best[si].it = it;
        }
    if (best[si].ik < 0) continue;
    const Path P = trace_score((p.theta_min_deg + best[si].it * p.theta_step_deg) / kDeg,
                               (p.kappa_min_h + best[si].ik * p.kappa_step_h) / h);
    best[si].sig = significance(P, signs[si], s);
  }
  const int si = best[0].sig >= best[1].sig ? 0 : 1;
  if (best[si].ik < 0) return z;
  const int sgn = signs[si], ik = best[si].ik, it = best[si].it;
  // refine theta0: centroid of the peak of the scores at the same curvature
  auto refine = [&](int kk, int tt) {
    std::vector<double> f(nt);
    for (int t = 0; t < nt; ++t) f[t] = sgn * score[kk][t];
    return p.theta_min_deg + peak_centroid(f, tt) * p.theta_step_deg;
  };
  // the best straight ray; a curved path is kept only where it beats it by more than the noise
  // of a mean along it (the extra freedom otherwise fits the noise)
  int ik_use = ik, it_use = it;
  const int ik0 = static_cast<int>(std::lround(-p.kappa_min_h / p.kappa_step_h));
  if (ik0 >= 0 && ik0 < nk && std::fabs(p.kappa_min_h + ik0 * p.kappa_step_h) < 1e-9) {
    int bt = -1;
    for (int t = 0; t < nt; ++t)
      if (!std::isnan(score[ik0][t]) && (bt < 0 || sgn * score[ik0][t] > sgn * score[ik0][bt])) bt = t;
    if (bt >= 0) {
      z.ray_inclination_deg = refine(ik0, bt);
      const Path Pk = trace_score((p.theta_min_deg + it * p.theta_step_deg) / kDeg,
                            (p.kappa_min_h + ik * p.kappa_step_h) / h);
      const double sd = std::max(s.noise, 1e-9) * std::sqrt(s.lc / std::max(Pk.n_scored * s.step, s.step));
      if (sgn * (score[ik][it] - score[ik0][bt]) < p.curved_gain * sd) {
        ik_use = ik0;
        it_use = bt;
      }
    }
  }
  const double theta0_deg = refine(ik_use, it_use);
  const double kappa = (p.kappa_min_h + ik_use * p.kappa_step_h) / h;
  const Path P = trace(theta0_deg / kDeg, kappa);

  z.sign = sgn;
  z.start_inclination_deg = theta0_deg;
  z.curvature = kappa;
  z.noise = s.noise;
  z.scored_length = P.n_scored * s.step;
  z.score = sgn * P.mean();
  z.significance = significance(P, sgn, s);
  int above = 0;
  for (std::size_t k = 0; k < P.v.size(); ++k)
    if (P.scored[k] && sgn * P.v[k] > s.thr) ++above;
  z.fraction_in_shear = P.n_scored > 0 ? static_cast<double>(above) / P.n_scored : 0;
  const double min_score = p.min_score > 0 ? p.min_score : 0.5 * s.thr;
  z.found = z.significance >= p.min_significance && z.score >= min_score;
  // centreline: the foot, then the path's points one spacing apart
  const int every = std::max(1, static_cast<int>(std::lround(g.spacing_x / s.step)));
  z.x.push_back(s.x0);
  z.y.push_back(s.y0);
  z.clipped.push_back(1);
  for (std::size_t k = 0; k < P.x.size(); k += every) {
    z.x.push_back(P.x[k]);
    z.y.push_back(P.y[k]);
    z.clipped.push_back(P.scored[k] ? 0 : 1);
  }
  if (P.x.back() != z.x.back()) {
    z.x.push_back(P.x.back());
    z.y.push_back(P.y.back());
    z.clipped.push_back(P.scored.back() ? 0 : 1);
  }
  // left the body through its top (not the far side): the end is within a window of the top
  // valid row
  z.reaches_surface = P.y.back() >= top_valid - 0.5 * wx;
  // inclinations (horizontal distance measured away from the wall)
  const auto sdist = [&](double x) { return (x - s.x0) * p.side; };
  z.chord_inclination_deg = std::atan2(P.y.back() - s.y0, sdist(P.x.back())) * kDeg;
  double ms = 0, my = 0, acc = 0;
  int n = 0;
  for (std::size_t k = 0; k < P.x.size(); ++k) {
      ms += sdist(P.x[k]);
      my += P.y[k];
      acc += std::atan2(P.ty[k], P.tx[k] * p.side);
      ++n;
    }
  if (n >= 2) {
    ms /= n;
    my /= n;
    double sxx = 0, sxy = 0;
    for (std::size_t k = 0; k < P.x.size(); ++k) {
        const double ds = sdist(P.x[k]) - ms;
        sxx += ds * ds;
        sxy += ds * (P.y[k] - my);
      }
    z.fit_inclination_deg = sxx > 0 ? std::atan(sxy / sxx) * kDeg : 90;
    z.mean_local_inclination_deg = acc / n * kDeg;
  }
  // ridge: the maximum of sgn omega^c across the path within one window, per spacing
  const double dd = 0.25 * std::min(g.spacing_x, g.spacing_y);
  for (std::size_t k = 0; k < P.x.size(); k += every) {
    if (!P.scored[k]) continue;
    const double nx = -P.ty[k], ny = P.tx[k];
    double bv = -std::numeric_limits<double>::infinity(), bd = 0;
    for (double d = -wx; d <= wx + 1e-12; d += dd) {
      double v;
      if (sample_valid(g, P.x[k] + d * nx, P.y[k] + d * ny, v) && sgn * v > bv) {
        bv = sgn * v;
        bd = d;
      }
    }
    z.ridge_x.push_back(P.x[k] + bd * nx);
    z.ridge_y.push_back(P.y[k] + bd * ny);
  }
  const Thickness t = thickness_across(g, P, sgn, s, p);
  z.thickness = t.mean_width;
  z.thickness_median = t.median_width;
  z.thickness_samples = t.samples;
  z.thickness_fwhm = t.fwhm;
  z.profile_peak = t.peak;
  return z;
}

RadialZone radial_scan(const Grid& g, const ShearZoneParams& p, const CurvedZone* cz) {
  RadialZone z;
  const CurvedZone none;
  const CurvedZone& curved = cz ? *cz : none;
  if (g.nx < 2 || g.ny < 2) return z;
  const Setup s = make_setup(g, p);
  const double wx = g.window_x > 0 ? g.window_x : 5 * g.spacing_x;
  const double allowance = 1.5 * std::hypot(wx, g.window_y > 0 ? g.window_y : wx) + g.spacing_x;
  const double max_len = 2 * std::hypot(g.nx * g.spacing_x + wx, g.ny * g.spacing_y + wx);
  const double min_len = p.min_radial_length > 0 ? p.min_radial_length : 3 * wx;
  const bool use_curved = curved.found && curved.x.size() >= 2;
  const double excl = std::max(0.5 * std::max(curved.thickness, curved.thickness_fwhm), 0.5 * wx);
  const double excl2 = excl * excl;
  const auto stop = [&](double x, double y) {
    if (y < s.y0 + s.bottom_excl) return true;
    if (!use_curved) return false;
    for (std::size_t k = 0; k < curved.x.size(); ++k) {
      const double dx = x - curved.x[k], dy = y - curved.y[k];
      if (dx * dx + dy * dy < excl2) return true;
    }
    return false;
  };
  const auto score_ok = [&](double x, double) { return std::fabs(x - s.x0) >= s.wall_excl; };
  const auto trace = [&](double psi_deg) {
    const double psi = psi_deg / kDeg;
    const double a = std::atan2(-std::cos(psi), p.side * std::sin(psi));
    return march(g, s.x0, s.top_y, a, 0.0, s.step, allowance, max_len, stop, score_ok);
  };
  const auto trace_score = [&](double psi_deg) {
    const double psi = psi_deg / kDeg;
    const double a = std::atan2(-std::cos(psi), p.side * std::sin(psi));
    return march<false>(g, s.x0, s.top_y, a, 0.0, s.step, allowance, max_len, stop, score_ok);
  };
  const double dpsi = 0.5;
  std::vector<double> psis, scores;
  for (double psi = p.psi_min_deg; psi <= p.psi_max_deg + 1e-9; psi += dpsi) {
    const Path P = trace_score(psi);
    psis.push_back(psi);
    scores.push_back(P.n_scored * s.step >= min_len ? P.mean()
                                                    : std::numeric_limits<double>::quiet_NaN());
  }
  const int n = static_cast<int>(psis.size());
  const int signs[2] = {+1, -1};
  int bk[2] = {-1, -1};
  double bsig[2] = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (int si = 0; si < 2; ++si) {
    if (p.radial_sign != 0 && p.radial_sign != signs[si]) continue;
    for (int k = 0; k < n; ++k)
      if (!std::isnan(scores[k]) && (bk[si] < 0 || signs[si] * scores[k] > signs[si] * scores[bk[si]]))
        bk[si] = k;
    if (bk[si] >= 0) bsig[si] = significance(trace_score(psis[bk[si]]), signs[si], s);
  }
  const int si = bsig[0] >= bsig[1] ? 0 : 1;
  const int k = bk[si];
  if (k < 0) return z;
  const int sgn = signs[si];
  std::vector<double> f(n);
  for (int q = 0; q < n; ++q) f[q] = sgn * scores[q];
  const double psi = p.psi_min_deg + peak_centroid(f, k) * dpsi;
  const Path P = trace(psi);
  z.sign = sgn;
  z.inclination_to_vertical_deg = psi;
  z.length = P.n_scored * s.step;
  z.score = sgn * P.mean();
  z.significance = significance(P, sgn, s);
  const double min_score = p.min_score > 0 ? p.min_score : 0.5 * s.thr;
  z.found = z.significance >= p.min_significance && z.score >= min_score;
  const Thickness t = thickness_across(g, P, sgn, s, p);
  z.thickness = t.mean_width;
  z.thickness_fwhm = t.fwhm;
  return z;
}

}  // namespace

CurvedZone find_curved_zone(const Grid& g, const ShearZoneParams& p) {
  const RadialZone r = radial_scan(g, p, nullptr);
  return curved_scan(g, p, &r);
}

RadialZone find_radial_zone(const Grid& g, const ShearZoneParams& p, const CurvedZone& curved) {
  return radial_scan(g, p, &curved);
}

RadialZone find_radial_zone(const Grid& g, const ShearZoneParams& p) {
  return find_radial_zone(g, p, find_curved_zone(g, p));
}

ShearZones find_shear_zones(const Grid& omega_c, const ShearZoneParams& p) {
  ShearZones zs;
  zs.curved = find_curved_zone(omega_c, p);
  zs.radial = find_radial_zone(omega_c, p, zs.curved);
  return zs;
}

}  // namespace dem
