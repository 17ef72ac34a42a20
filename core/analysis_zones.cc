// analysis_zones.cc: shear zones as ridges of the omega^c field (see analysis_zones.h).
#include "core/analysis_zones.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/analysis_shear.h"

namespace dem {
namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

// One ridge point: its node, its subpixel position [m], its unit direction along the ridge and
// the smoothed height sigma f there [deg].
struct RidgePoint {
  int i, j;
  double x, y, tx, ty, h;
};

// Angle of direction (dx, dy) to the horizontal in (-90, 90] [deg].
double line_angle(double dx, double dy) {
  if (dx < 0 || (dx == 0 && dy < 0)) { dx = -dx; dy = -dy; }
  double a = std::atan2(dy, dx) * kDeg;
  if (a <= -90) a += 180;
  return a;
}

// Ridge nodes of f = sgn * smoothed field (analysis_zones.h, step 2).
std::vector<RidgePoint> ridge_points(const Grid& sm, const std::vector<double>& coverage, int sgn,
                                     double level, double min_coverage) {
  std::vector<RidgePoint> out;
  const double sx = sm.spacing_x, sy = sm.spacing_y;
  auto f = [&](int i, int j) { return sgn * sm.at(i, j); };
  for (int j = 1; j + 1 < sm.ny; ++j)
    for (int i = 1; i + 1 < sm.nx; ++i) {
      bool inside = true;
      for (int b = -1; b <= 1 && inside; ++b)
        for (int a = -1; a <= 1 && inside; ++a) inside = sm.count(i + a, j + b) > 0;
      if (!inside || f(i, j) < level) continue;
      // near the body's edge the smoothing sees one side of a band only, which moves its ridge
      if (coverage[static_cast<std::size_t>(j) * sm.nx + i] < min_coverage) continue;
      const double gx = (f(i + 1, j) - f(i - 1, j)) / (2 * sx);
      const double gy = (f(i, j + 1) - f(i, j - 1)) / (2 * sy);
      const double hxx = (f(i + 1, j) - 2 * f(i, j) + f(i - 1, j)) / (sx * sx);
      const double hyy = (f(i, j + 1) - 2 * f(i, j) + f(i, j - 1)) / (sy * sy);
      const double hxy =
          (f(i + 1, j + 1) - f(i + 1, j - 1) - f(i - 1, j + 1) + f(i - 1, j - 1)) / (4 * sx * sy);
      // eigenvalues of the symmetric Hessian, l1 <= l2, and the eigenvector n of l1
      const double m = 0.5 * (hxx + hyy), d = std::sqrt(0.25 * (hxx - hyy) * (hxx - hyy) + hxy * hxy);
      const double l1 = m - d, l2 = m + d;
      if (!(l1 < 0) || std::fabs(l1) <= std::fabs(l2)) continue;
      double nx, ny;
      if (std::fabs(hxy) > 1e-300) { nx = l1 - hyy; ny = hxy; }
      else if (hxx <= hyy) { nx = 1; ny = 0; }
      else { nx = 0; ny = 1; }
      const double nn = std::hypot(nx, ny);
      nx /= nn; ny /= nn;
      const double t = -(gx * nx + gy * ny) / l1;  // the maximum across, along n
      if (std::fabs(t * nx) > 0.5 * sx || std::fabs(t * ny) > 0.5 * sy) continue;
      out.push_back({i, j, sm.x(i) + t * nx, sm.y(j) + t * ny, -ny, nx, f(i, j)});
    }
  return out;
}

struct Line {
  std::vector<RidgePoint> pts;
};

// Links ridge points into polylines (analysis_zones.h, step 3).
std::vector<Line> link(std::vector<RidgePoint> pts, const Grid& g, double radius, double cos_turn) {
  std::sort(pts.begin(), pts.end(), [](const RidgePoint& a, const RidgePoint& b) { return a.h > b.h; });
  std::vector<int> at(static_cast<std::size_t>(g.nx) * g.ny, -1);
  for (std::size_t k = 0; k < pts.size(); ++k) at[static_cast<std::size_t>(pts[k].j) * g.nx + pts[k].i] = int(k);
  std::vector<uint8_t> used(pts.size(), 0);
  const int ri = static_cast<int>(std::ceil(radius / g.spacing_x));
  const int rj = static_cast<int>(std::ceil(radius / g.spacing_y));
  const double sp = std::min(g.spacing_x, g.spacing_y);
  auto next = [&](const RidgePoint& c, double tx, double ty) {
    int best = -1;
    double cost = std::numeric_limits<double>::infinity();
    for (int b = -rj; b <= rj; ++b)
      for (int a = -ri; a <= ri; ++a) {
        const int i = c.i + a, j = c.j + b;
        if (i < 0 || j < 0 || i >= g.nx || j >= g.ny) continue;
        const int k = at[static_cast<std::size_t>(j) * g.nx + i];
        if (k < 0 || used[k]) continue;
        const RidgePoint& q = pts[k];
        const double dx = q.x - c.x, dy = q.y - c.y, l = std::hypot(dx, dy);
        if (l <= 0 || l > radius) continue;
        const double ca = (dx * tx + dy * ty) / l;
        if (ca < cos_turn || std::fabs(q.tx * tx + q.ty * ty) < cos_turn) continue;
        const double c2 = l / sp * (2 - ca);  // near and straight ahead first
        if (c2 < cost) { cost = c2; best = k; }
      }
    return best;
  };
  std::vector<Line> lines;
  for (std::size_t s = 0; s < pts.size(); ++s) {
    if (used[s]) continue;
    used[s] = 1;
    std::vector<RidgePoint> fwd{pts[s]}, back;
    for (int dir : {+1, -1}) {
      std::vector<RidgePoint>& side = dir > 0 ? fwd : back;
      RidgePoint c = pts[s];
      double tx = dir * c.tx, ty = dir * c.ty;
      for (int k; (k = next(c, tx, ty)) >= 0;) {
        used[k] = 1;
        RidgePoint q = pts[k];
        // the step's direction, smoothed with the ridge's own, carries the walk on
        const double dx = q.x - c.x, dy = q.y - c.y, l = std::hypot(dx, dy);
        const double sgn = q.tx * tx + q.ty * ty >= 0 ? 1.0 : -1.0;
        double nx = 0.5 * (dx / l + sgn * q.tx), ny = 0.5 * (dy / l + sgn * q.ty);
        const double nl = std::hypot(nx, ny);
        tx = nx / nl; ty = ny / nl;
        side.push_back(q);
        c = q;
      }
    }
    Line L;
    for (auto it = back.rbegin(); it != back.rend(); ++it) L.pts.push_back(*it);
    L.pts.insert(L.pts.end(), fwd.begin(), fwd.end());
    // the ridge points beside it are part of it
    for (const RidgePoint& c : L.pts)
      for (int b = -2; b <= 2; ++b)
        for (int a = -2; a <= 2; ++a) {
          const int i = c.i + a, j = c.j + b;
          if (i < 0 || j < 0 || i >= g.nx || j >= g.ny) continue;
          const int k = at[static_cast<std::size_t>(j) * g.nx + i];
          if (k >= 0 && !used[k] && std::hypot(pts[k].x - c.x, pts[k].y - c.y) <= 1.5 * sp) used[k] = 1;
        }
    lines.push_back(std::move(L));
  }
  return lines;
}

// Outward unit direction at the end of a polyline (front = its first point): over up to its
// last four segments.
void end_direction(const Line& L, bool front, double& ux, double& uy) {
  const std::size_t n = L.pts.size();
  const std::size_t m = std::min<std::size_t>(4, n - 1);
  const RidgePoint& e = front ? L.pts[0] : L.pts[n - 1];
  const RidgePoint& b = front ? L.pts[m] : L.pts[n - 1 - m];
  ux = e.x - b.x; uy = e.y - b.y;
  const double l = std::hypot(ux, uy);
  if (l > 0) { ux /= l; uy /= l; } else { ux = e.tx; uy = e.ty; }
}

// Joins polylines whose ends face each other within `gap` (analysis_zones.h, step 4): an end of
// a and an end of b whose outward directions are opposed within 30 deg, the gap between them
// running along both.
void merge(std::vector<Line>& lines, double gap) {
  const double c30 = std::cos(30 / kDeg);
  for (bool joined = true; joined;) {
    joined = false;
    for (std::size_t a = 0; a < lines.size() && !joined; ++a)
      for (std::size_t b = a + 1; b < lines.size() && !joined; ++b)
        for (int ea = 0; ea < 2 && !joined; ++ea)
          for (int eb = 0; eb < 2 && !joined; ++eb) {
            Line &A = lines[a], &B = lines[b];
            if (A.pts.size() < 2 || B.pts.size() < 2) continue;
            double ax, ay, bx, by;
            end_direction(A, ea == 0, ax, ay);
            end_direction(B, eb == 0, bx, by);
            const RidgePoint& pa = ea == 0 ? A.pts.front() : A.pts.back();
            const RidgePoint& pb = eb == 0 ? B.pts.front() : B.pts.back();
            const double gx = pb.x - pa.x, gy = pb.y - pa.y, gl = std::hypot(gx, gy);
            if (gl > gap || -(ax * bx + ay * by) < c30) continue;
            if (gl > 0 && ((gx * ax + gy * ay) / gl < c30 || -(gx * bx + gy * by) / gl < c30)) continue;
            // a runs into its end ea, b out of its end eb
            if (ea == 0) std::reverse(A.pts.begin(), A.pts.end());
            if (eb == 1) std::reverse(B.pts.begin(), B.pts.end());
            A.pts.insert(A.pts.end(), B.pts.begin(), B.pts.end());
            lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(b));
            joined = true;
          }
  }
}

// The zone of a polyline: geometry, heights on the unsmoothed field, thickness (the
// significance is the caller's, with the noise away from the zones).
RidgeZone measure(const Line& L, int sgn, const Grid& g, const RidgeZones& all,
                  const RidgeZoneParams& p, double lc, double half_width) {
  RidgeZone z;
  z.sign = sgn;
  const std::size_t n = L.pts.size();
  std::vector<double> arc(n, 0.0);
  for (std::size_t k = 1; k < n; ++k)
    arc[k] = arc[k - 1] + std::hypot(L.pts[k].x - L.pts[k - 1].x, L.pts[k].y - L.pts[k - 1].y);
  z.length = arc[n - 1];
  // from the lower end to the upper one
  const bool flip = std::fabs(L.pts[n - 1].y - L.pts[0].y) > g.spacing_y
                        ? L.pts[n - 1].y < L.pts[0].y
                        : L.pts[n - 1].x < L.pts[0].x;
  for (std::size_t k = 0; k < n; ++k) {
    const RidgePoint& q = L.pts[flip ? n - 1 - k : k];
    z.x.push_back(q.x);
    z.y.push_back(q.y);
  }
  if (flip) {
    std::reverse(arc.begin(), arc.end());
    for (double& a : arc) a = z.length - a;
  }
  z.start_x = z.x.front(); z.start_y = z.y.front();
  z.end_x = z.x.back(); z.end_y = z.y.back();
  z.chord_inclination_deg = line_angle(z.end_x - z.start_x, z.end_y - z.start_y);
  // principal axis of the points
  const double mx = std::accumulate(z.x.begin(), z.x.end(), 0.0) / n;
  const double my = std::accumulate(z.y.begin(), z.y.end(), 0.0) / n;
  double sxx = 0, syy = 0, sxy = 0;
  for (std::size_t k = 0; k < n; ++k) {
    sxx += (z.x[k] - mx) * (z.x[k] - mx);
    syy += (z.y[k] - my) * (z.y[k] - my);
    sxy += (z.x[k] - mx) * (z.y[k] - my);
  }
  const double th = 0.5 * std::atan2(2 * sxy, sxx - syy);
  z.inclination_deg = line_angle(std::cos(th), std::sin(th));
  // heights on the unsmoothed field
  double sum = 0, peak = -std::numeric_limits<double>::infinity();
  int m = 0;
  for (std::size_t k = 0; k < n; ++k) {
    double v;
    if (!sample_valid(g, z.x[k], z.y[k], v)) continue;
    sum += sgn * v;
    peak = std::max(peak, sgn * v);
    ++m;
  }
  const double mean = m > 0 ? sum / m : 0;
  z.mean_deg = sgn * mean;
  z.peak_deg = m > 0 ? sgn * peak : 0;
  // profiles across, one station per grid spacing over the middle 10-90% of the length, centred
  // on the polyline averaged over one window of arc length (a ridge point follows the noise's
  // maxima across the band: profiles centred on it would have a higher, narrower peak)
  std::vector<double> cxs(n), cys(n);
  for (std::size_t k = 0; k < n; ++k) {
    double sx = 0, sy = 0;
    int c = 0;
    for (std::size_t q = 0; q < n; ++q)
      if (std::fabs(arc[q] - arc[k]) <= 0.5 * lc) { sx += z.x[q]; sy += z.y[q]; ++c; }
    cxs[k] = sx / c;
    cys[k] = sy / c;
  }
  const double sp = std::min(g.spacing_x, g.spacing_y), dd = 0.25 * sp;
  const int nd = 2 * static_cast<int>(std::ceil(half_width / dd)) + 1;
  const double d0 = -(nd / 2) * dd;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::vector<double>> at(nd);
  int stations = 0;
  double next_station = 0.1 * z.length;
  for (std::size_t k = 0; k < n; ++k) {
    if (arc[k] < next_station || arc[k] > 0.9 * z.length) continue;
    next_station = arc[k] + sp;
    const std::size_t k0 = k >= 2 ? k - 2 : 0, k1 = std::min(n - 1, k + 2);
    double tx = cxs[k1] - cxs[k0], ty = cys[k1] - cys[k0];
    const double tl = std::hypot(tx, ty);
    if (!(tl > 0)) continue;
    tx /= tl; ty /= tl;
    ++stations;
    for (int q = 0; q < nd; ++q) {
      const double d = d0 + q * dd;
      double v;
      if (sample_valid(g, cxs[k] - d * ty, cys[k] + d * tx, v)) at[q].push_back(sgn * v);
    }
  }
  if (stations == 0) return z;
  std::vector<double> prof(nd);
  for (int q = 0; q < nd; ++q)
    prof[q] = static_cast<int>(at[q].size()) * 2 >= stations ? median_of(at[q]) : nan;
  const double near = std::max(g.spacing_x, g.spacing_y);
  double top = 0;
  const double w = width_above(prof, d0, dd, near, p.threshold_deg, &top);
  z.thickness = w > 0 ? w : 0;
  const double base = sgn * all.median;
  const double h = width_above(prof, d0, dd, near, base + 0.5 * (top - base));
  z.thickness_fwhm = h > 0 ? h : 0;
  return z;
}

}  // namespace

Grid smooth_grid(const Grid& g, double sigma, std::vector<double>* coverage) {
  Grid out = g;
  if (coverage) {
    coverage->assign(g.values.size(), 0.0);
    for (std::size_t k = 0; k < g.values.size(); ++k) (*coverage)[k] = g.counts[k] > 0 ? 1.0 : 0.0;
  }
  if (g.nx == 0 || g.ny == 0 || !(sigma > 0)) return out;
  // separable: along x, then along y, each a weighted mean over the valid windows
  auto kernel = [&](double h) {
    const int r = static_cast<int>(std::ceil(3 * sigma / h));
    std::vector<double> k(2 * r + 1);
    for (int q = -r; q <= r; ++q) k[q + r] = std::exp(-0.5 * (q * h / sigma) * (q * h / sigma));
    return k;
  };
  const std::vector<double> kx = kernel(g.spacing_x), ky = kernel(g.spacing_y);
  const int rx = static_cast<int>(kx.size() / 2), ry = static_cast<int>(ky.size() / 2);
  const double full = std::accumulate(kx.begin(), kx.end(), 0.0) * std::accumulate(ky.begin(), ky.end(), 0.0);
  const std::size_t N = g.values.size();
  std::vector<double> v1(N, 0.0), w1(N, 0.0);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      double s = 0, w = 0;
      for (int q = -rx; q <= rx; ++q) {
        const int a = i + q;
        if (a < 0 || a >= g.nx || g.count(a, j) <= 0) continue;
        s += kx[q + rx] * g.at(a, j);
        w += kx[q + rx];
      }
      v1[static_cast<std::size_t>(j) * g.nx + i] = s;
      w1[static_cast<std::size_t>(j) * g.nx + i] = w;
    }
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      double s = 0, w = 0;
      for (int q = -ry; q <= ry; ++q) {
        const int b = j + q;
        if (b < 0 || b >= g.ny) continue;
        s += ky[q + ry] * v1[static_cast<std::size_t>(b) * g.nx + i];
        w += ky[q + ry] * w1[static_cast<std::size_t>(b) * g.nx + i];
      }
      out.at(i, j) = g.count(i, j) > 0 && w > 0 ? s / w : 0.0;
      if (coverage && g.count(i, j) > 0) (*coverage)[static_cast<std::size_t>(j) * g.nx + i] = w / full;
    }
  return out;
}

RidgeZones find_ridge_zones(const Grid& g, const RidgeZoneParams& p) {
  RidgeZones r;
  if (g.nx < 3 || g.ny < 3) return r;
  const double wx = g.window_x > 0 ? g.window_x : 5 * g.spacing_x;
  const double lc = std::max(wx, g.spacing_x);
  const double sp = std::min(g.spacing_x, g.spacing_y);
  std::vector<double> vals;
  for (std::size_t k = 0; k < g.size(); ++k)
    if (g.counts[k] > 0) vals.push_back(g.values[k]);
  r.median = median_of(vals);
  for (double& v : vals) v = std::fabs(v - r.median);
  r.noise = 1.4826 * median_of(vals);
  std::vector<double> coverage;
  const Grid sm = smooth_grid(g, p.smooth > 0 ? p.smooth : 0.5 * wx, &coverage);
  const double level = p.ridge_level > 0 ? p.ridge_level : 0.5 * p.threshold_deg;
  const double radius = p.link_radius > 0 ? p.link_radius : 2 * sp;
  const double gap = p.merge_gap > 0 ? p.merge_gap : wx;
  const double min_len = p.min_length > 0 ? p.min_length : 3 * wx;
  const double min_mean = p.min_mean > 0 ? p.min_mean : p.threshold_deg;
  const double half = p.profile_half_width > 0 ? p.profile_half_width : 3 * wx;
  const double cos_turn = std::cos(p.max_turn_deg / kDeg);
  std::vector<RidgeZone> cand;
  for (int sgn : {+1, -1}) {
    if (p.sign != 0 && p.sign != sgn) continue;
    // relative to the field's median, so that a uniform offset makes no ridge
    const std::vector<RidgePoint> pts =
        ridge_points(sm, coverage, sgn, level + sgn * r.median, p.min_coverage);
    r.ridge_points += static_cast<int>(pts.size());
    std::vector<Line> lines = link(pts, g, radius, cos_turn);
    merge(lines, gap);
    for (const Line& L : lines) {
      if (L.pts.size() < 2) continue;
      RidgeZone z = measure(L, sgn, g, r, p, lc, half);
      // candidates: long enough and at least half as high as a zone (the structures that the
      // noise is not measured on)
      if (z.length >= min_len && z.sign * (z.mean_deg - r.median) >= 0.5 * min_mean)
        cand.push_back(std::move(z));
    }
  }
  // the noise and median of the field away from the candidates (beyond one window of their
  // points), where at least a quarter of the body is left: the zones themselves would raise it
  std::vector<uint8_t> near(g.size(), 0);
  const int ri = static_cast<int>(std::ceil(lc / g.spacing_x)), rj = static_cast<int>(std::ceil(lc / g.spacing_y));
  for (const RidgeZone& z : cand)
    for (std::size_t k = 0; k < z.x.size(); ++k) {
      const int ci = static_cast<int>(std::lround((z.x[k] - g.origin_x) / g.spacing_x));
      const int cj = static_cast<int>(std::lround((z.y[k] - g.origin_y) / g.spacing_y));
      for (int b = std::max(0, cj - rj); b <= std::min(g.ny - 1, cj + rj); ++b)
        for (int a = std::max(0, ci - ri); a <= std::min(g.nx - 1, ci + ri); ++a)
          if (std::hypot(g.x(a) - z.x[k], g.y(b) - z.y[k]) <= lc) near[static_cast<std::size_t>(b) * g.nx + a] = 1;
    }
  std::vector<double> away;
  for (std::size_t k = 0; k < g.size(); ++k)
    if (g.counts[k] > 0 && !near[k]) away.push_back(g.values[k]);
  double median = r.median, noise = r.noise;
  if (away.size() * 4 >= vals.size()) {
    median = median_of(away);
    for (double& v : away) v = std::fabs(v - median);
    noise = 1.4826 * median_of(away);
  }
  for (RidgeZone& z : cand) {
    z.significance = z.sign * (z.mean_deg - median) /
                     (std::max(noise, 1e-9) * std::sqrt(lc / std::max(z.length, lc)));
    if (z.sign * (z.mean_deg - r.median) >= min_mean && z.significance >= p.min_significance)
      r.zones.push_back(std::move(z));
  }
  r.median = median;
  r.noise = noise;
  std::sort(r.zones.begin(), r.zones.end(),
            [](const RidgeZone& a, const RidgeZone& b) { return a.significance > b.significance; });
  return r;
}

}  // namespace dem
