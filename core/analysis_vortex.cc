// analysis_vortex.cc: fluctuations, Gaussian gridding, Gamma1/Gamma2 vortex detection.
#include "core/analysis_vortex.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dem {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Uniform bucket grid of grain indices for radius queries.
struct Buckets {
  double x0 = 0, y0 = 0, h = 1;
  int nx = 0, ny = 0;
  std::vector<int> start, items;
  Buckets(const Frame& f, double cell) : h(cell) {
    const Rect b = grain_bounds(f);
    x0 = b.x0;
    y0 = b.y0;
    nx = std::max(1, static_cast<int>((b.x1 - b.x0) / h) + 1);
    ny = std::max(1, static_cast<int>((b.y1 - b.y0) / h) + 1);
    start.assign(static_cast<std::size_t>(nx) * ny + 1, 0);
    std::vector<int> key(f.size());
    for (std::size_t g = 0; g < f.size(); ++g) {
      key[g] = cell_of(f.x[g], f.y[g]);
      ++start[key[g] + 1];
    }
    for (std::size_t c = 0; c + 1 < start.size(); ++c) start[c + 1] += start[c];
    items.resize(f.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t g = 0; g < f.size(); ++g) items[fill[key[g]]++] = static_cast<int>(g);
  }
  int cell_of(double x, double y) const {
    const int i = std::clamp(static_cast<int>((x - x0) / h), 0, nx - 1);
    const int j = std::clamp(static_cast<int>((y - y0) / h), 0, ny - 1);
    return j * nx + i;
  }
  template <class F>
  void around(double x, double y, double r, F fn) const {
    const int i0 = std::clamp(static_cast<int>((x - r - x0) / h), 0, nx - 1);
    const int i1 = std::clamp(static_cast<int>((x + r - x0) / h), 0, nx - 1);
    const int j0 = std::clamp(static_cast<int>((y - r - y0) / h), 0, ny - 1);
    const int j1 = std::clamp(static_cast<int>((y + r - y0) / h), 0, ny - 1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const int c = j * nx + i;
        for (int k = start[c]; k < start[c + 1]; ++k) fn(items[k]);
      }
  }
};

// Solve the symmetric 3x3 system A x = b by Cramer's rule; false if (nearly) singular.
bool solve3(const double A[3][3], const double b[3], double x[3]) {
  auto det3 = [](const double M[3][3]) {
    return M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
           M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
           M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  };
  const double d = det3(A);
  const double scale = std::fabs(A[0][0] * A[1][1] * A[2][2]) + 1e-300;
  if (std::fabs(d) < 1e-10 * scale) return false;
  for (int c = 0; c < 3; ++c) {
    double M[3][3];
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) M[r][k] = k == c ? b[r] : A[r][k];
    x[c] = det3(M) / d;
  }
  return true;
}

Grid make_grid(const Rect& b, double h) {
  Grid g;
  g.nx = std::max(1, static_cast<int>(std::floor((b.x1 - b.x0) / h)));
  g.ny = std::max(1, static_cast<int>(std::floor((b.y1 - b.y0) / h)));
  g.spacing_x = g.spacing_y = h;
  g.origin_x = b.x0 + 0.5 * (b.x1 - b.x0 - (g.nx - 1) * h);  // centred in the bounds
  g.origin_y = b.y0 + 0.5 * (b.y1 - b.y0 - (g.ny - 1) * h);
  g.values.assign(static_cast<std::size_t>(g.nx) * g.ny, 0.0);
  g.counts.assign(g.values.size(), 0);
  return g;
}

}  // namespace

Fluctuations displacement_fluctuations(const Frame& f, FluctuationMode mode, double radius) {
  const std::size_t n = f.size();
  Fluctuations u;
  u.ux.assign(n, 0.0);
  u.uy.assign(n, 0.0);
  if (n == 0) return u;
  for (std::size_t g = 0; g < n; ++g) {
    u.mean_dx += f.dx[g];
    u.mean_dy += f.dy[g];
  }
  u.mean_dx /= static_cast<double>(n);
  u.mean_dy /= static_cast<double>(n);
  if (mode == FluctuationMode::kGlobalMean) {
    for (std::size_t g = 0; g < n; ++g) {
      u.ux[g] = f.dx[g] - u.mean_dx;
      u.uy[g] = f.dy[g] - u.mean_dy;
    }
    return u;
  }
  if (!(radius > 0)) throw std::invalid_argument("displacement_fluctuations: radius must be > 0");
  const Buckets bk(f, radius);
  const double r2 = radius * radius;
  for (std::size_t g = 0; g < n; ++g) {
    // normal equations of d = a + B (x - x_g), unknowns (a, Bx, By), per component
    double A[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, bx[3] = {0, 0, 0}, by[3] = {0, 0, 0};
    bk.around(f.x[g], f.y[g], radius, [&](int k) {
      const double ex = f.x[k] - f.x[g], ey = f.y[k] - f.y[g];
      if (ex * ex + ey * ey > r2) return;
      const double phi[3] = {1, ex, ey};
      for (int a = 0; a < 3; ++a) {
        for (int c = 0; c < 3; ++c) A[a][c] += phi[a] * phi[c];
        bx[a] += phi[a] * f.dx[k];
        by[a] += phi[a] * f.dy[k];
      }
    });
    double sx[3], sy[3];
    if (solve3(A, bx, sx) && solve3(A, by, sy)) {
      u.ux[g] = f.dx[g] - sx[0];
      u.uy[g] = f.dy[g] - sy[0];
    } else {  // too few or collinear neighbours: local mean
      u.ux[g] = f.dx[g] - bx[0] / A[0][0];
      u.uy[g] = f.dy[g] - by[0] / A[0][0];
    }
  }
  return u;
}

VortexField find_vortices(const Frame& f, const std::vector<double>& ux,
                          const std::vector<double>& uy, const VortexParams& p) {
  if (!(p.d50 > 0)) throw std::invalid_argument("find_vortices: d50 must be > 0");
  if (ux.size() != f.size() || uy.size() != f.size())
    throw std::invalid_argument("find_vortices: ux, uy must have n entries");
  const double h = p.spacing > 0 ? p.spacing : p.d50;
  const double sigma = p.sigma > 0 ? p.sigma : p.d50;
  const double R = p.radius > 0 ? p.radius : 2.5 * p.d50;
  const double min_area = p.min_area > 0 ? p.min_area : kPi * 2.25 * p.d50 * p.d50;
  const Rect b = p.bounds.x1 > p.bounds.x0 ? p.bounds : grain_bounds(f);

  VortexField out;
  out.ux = make_grid(b, h);
  if (f.size() == 0) {
    out.uy = out.vorticity = out.gamma1 = out.gamma2 = out.ux;
    return out;
  }
  Grid& gx = out.ux;
  const int nx = gx.nx, ny = gx.ny;
  const std::size_t nn = static_cast<std::size_t>(nx) * ny;
  out.uy = gx;
  Grid& gy = out.uy;
  // 1. Gaussian gridding (normalised kernel average)
  std::vector<double> wsum(nn, 0.0);
  const double cut = 3 * sigma, inv2s2 = 0.5 / (sigma * sigma);
  for (std::size_t g = 0; g < f.size(); ++g) {
    const int i0 = std::max(0, static_cast<int>(std::ceil((f.x[g] - cut - gx.origin_x) / h)));
    const int i1 = std::min(nx - 1, static_cast<int>(std::floor((f.x[g] + cut - gx.origin_x) / h)));
    const int j0 = std::max(0, static_cast<int>(std::ceil((f.y[g] - cut - gx.origin_y) / h)));
    const int j1 = std::min(ny - 1, static_cast<int>(std::floor((f.y[g] + cut - gx.origin_y) / h)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const double ex = gx.x(i) - f.x[g], ey = gx.y(j) - f.y[g];
        const double d2 = ex * ex + ey * ey;
        if (d2 > cut * cut) continue;
        const double w = std::exp(-d2 * inv2s2);
        const std::size_t k = static_cast<std::size_t>(j) * nx + i;
        wsum[k] += w;
        gx.values[k] += w * ux[g];
        gy.values[k] += w * uy[g];
      }
  }
  double rms = 0;
  int nvalid = 0;
  for (std::size_t k = 0; k < nn; ++k) {
    if (wsum[k] >= 0.3) {
      gx.values[k] /= wsum[k];
      gy.values[k] /= wsum[k];
      gx.counts[k] = gy.counts[k] = 1;
      rms += gx.values[k] * gx.values[k] + gy.values[k] * gy.values[k];
      ++nvalid;
    } else {
      gx.values[k] = gy.values[k] = 0;
    }
  }
  rms = nvalid > 0 ? std::sqrt(rms / nvalid) : 0.0;
  out.vorticity = gx;
  out.gamma1 = gx;
  out.gamma2 = gx;
  for (Grid* g : {&out.vorticity, &out.gamma1, &out.gamma2})
    std::fill(g->values.begin(), g->values.end(), 0.0);
  auto valid = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < nx && j < ny && gx.count(i, j) > 0;
  };
  // 2. vorticity by central (or one-sided) differences
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      if (!valid(i, j)) continue;
      auto diff = [&](const Grid& g, int di, int dj) {
        const bool a = valid(i + di, j + dj), c = valid(i - di, j - dj);
        if (a && c) return (g.at(i + di, j + dj) - g.at(i - di, j - dj)) / (2 * h);
        if (a) return (g.at(i + di, j + dj) - g.at(i, j)) / h;
        if (c) return (g.at(i, j) - g.at(i - di, j - dj)) / h;
        return 0.0;
      };
      out.vorticity.at(i, j) = diff(gy, 1, 0) - diff(gx, 0, 1);
    }
  // 3. Gamma1, Gamma2 over the disc of radius R
  const int m = static_cast<int>(std::floor(R / h + 1e-9));
  const double floor_mag = p.min_rel_magnitude * rms;
  int full = 0;  // nodes of a complete disc
  for (int b2 = -m; b2 <= m; ++b2)
    for (int a2 = -m; a2 <= m; ++a2) full += a2 * a2 + b2 * b2 <= m * m;
  if (rms > 0) {
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (!valid(i, j)) continue;
        double mx = 0, my = 0;
        int cnt = 0;
        for (int b2 = -m; b2 <= m; ++b2)
          for (int a2 = -m; a2 <= m; ++a2) {
            if (a2 * a2 + b2 * b2 > m * m || !valid(i + a2, j + b2)) continue;
            mx += gx.at(i + a2, j + b2);
            my += gy.at(i + a2, j + b2);
            ++cnt;
          }
        // only nodes whose whole disc lies in the body: a truncated disc biases Gamma2
        // (a half disc of simple shear already gives 0.68 > 2/pi)
        if (cnt < full || cnt < 3) continue;
        mx /= cnt;
        my /= cnt;
        double g1 = 0, g2 = 0, dev2 = 0;
        int nm = 0;
        for (int b2 = -m; b2 <= m; ++b2)
          for (int a2 = -m; a2 <= m; ++a2) {
            if ((a2 == 0 && b2 == 0) || a2 * a2 + b2 * b2 > m * m || !valid(i + a2, j + b2))
              continue;
            const double px = a2 * h, py = b2 * h, pl = std::hypot(px, py);
            const double vx = gx.at(i + a2, j + b2), vy = gy.at(i + a2, j + b2);
            const double vl = std::hypot(vx, vy);
            if (vl > 0) g1 += (px * vy - py * vx) / (pl * vl);
            const double wx = vx - mx, wy = vy - my, wl = std::hypot(wx, wy);
            if (wl > 0) g2 += (px * wy - py * wx) / (pl * wl);
            dev2 += wl * wl;
            ++nm;
          }
        if (nm == 0) continue;
        out.gamma1.at(i, j) = g1 / nm;
        if (std::sqrt(dev2 / nm) >= floor_mag && dev2 > 0) out.gamma2.at(i, j) = g2 / nm;
      }
  }
  // 4. connected regions of |Gamma2| > threshold, by sense
  std::vector<int> label(nn, -1);
  std::vector<int> stack;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const std::size_t k0 = static_cast<std::size_t>(j) * nx + i;
      const double g0 = out.gamma2.values[k0];
      if (label[k0] >= 0 || std::fabs(g0) <= p.threshold) continue;
      const int sense = g0 > 0 ? 1 : -1;
      Vortex v;
      v.sense = sense;
      double sw = 0, swx = 0, swy = 0;
      label[k0] = 1;
      stack.assign(1, static_cast<int>(k0));
      while (!stack.empty()) {
        const int k = stack.back();
        stack.pop_back();
        const int ci = k % nx, cj = k / nx;
        const double gv = std::fabs(out.gamma2.values[k]);
        const double w = gv - p.threshold + 1e-12;
        sw += w;
        swx += w * gx.x(ci);
        swy += w * gx.y(cj);
        ++v.nodes;
        v.circulation += out.vorticity.values[k] * h * h;
        v.peak_gamma1 = std::max(v.peak_gamma1, std::fabs(out.gamma1.values[k]));
        const int nbr[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
        for (const auto& d : nbr) {
          const int ni = ci + d[0], nj = cj + d[1];
          if (ni < 0 || nj < 0 || ni >= nx || nj >= ny) continue;
          const int kk = nj * nx + ni;
          if (label[kk] >= 0 || out.gamma2.values[kk] * sense <= p.threshold) continue;
          label[kk] = 1;
          stack.push_back(kk);
        }
      }
      v.area = v.nodes * h * h;
      if (v.area < min_area) continue;
      v.x = swx / sw;
      v.y = swy / sw;
      v.diameter = 2 * std::sqrt(v.area / kPi);
      v.mean_vorticity = v.circulation / v.area;
      out.vortices.push_back(v);
    }
  return out;
}

VortexField find_vortices(const Frame& f, const VortexParams& p) {
  const Fluctuations u = displacement_fluctuations(f);
  return find_vortices(f, u.ux, u.uy, p);
}

}  // namespace dem
