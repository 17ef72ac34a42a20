// analysis_grid.cc: exact window void ratios and window means (see analysis_grid.h).
#include "core/analysis_grid.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace dem {
namespace {

constexpr double kPi = 3.14159265358979323846;

double clampd(double v, double lo, double hi) { return v < lo ? lo : (v > hi ? hi : v); }
double sgn(double v) { return v < 0 ? -1.0 : 1.0; }

// Area of the disc x^2 + y^2 <= R^2 inside [0, X] x [0, Y], for 0 <= X, Y <= R (closed form).
// Corner inside the disc: the rectangle X Y. Otherwise the strip x in [0, Xc], Xc = sqrt(R^2-Y^2),
// is full height Y and x in [Xc, X] is bounded by the circle: int sqrt(R^2-x^2) dx = S(x).
double disc_quadrant(double R, double X, double Y) {
  if (X <= 0 || Y <= 0) return 0;
  if (X * X + Y * Y <= R * R) return X * Y;
  // S(x) with s = sqrt(R^2 - x^2) given; asin(x/R) = atan2(x, s) is well conditioned near x = R
  auto S = [R](double x, double s) { return 0.5 * (x * s + R * R * std::atan2(x, s)); };
  const double xc = std::sqrt(std::max(0.0, R * R - Y * Y));
  return xc * Y + S(X, std::sqrt(std::max(0.0, (R - X) * (R + X)))) - S(xc, Y);
}

// Signed, clamped version: area of the disc inside the rectangle spanned by (0,0) and (X,Y);
// odd in X and in Y, so a rectangle's area follows by inclusion-exclusion of its corners.
double disc_corner(double R, double X, double Y) {
  X = clampd(X, -R, R);
  Y = clampd(Y, -R, R);
  return sgn(X) * sgn(Y) * disc_quadrant(R, std::fabs(X), std::fabs(Y));
}

// Volume of the ball x^2+y^2+z^2 <= r^2 over [0, X] x [0, Y] (all z), 0 <= X, Y <= r:
// q = int_0^X int_0^Y 2 sqrt(r^2-x^2-y^2) dy dx. For the corner inside the circle the inner
// integral is (y sqrt(rho^2-y^2) + rho^2 asin(y/rho)) with rho^2 = r^2 - x^2; the asin term is
// integrated by parts, leaving int (x^2 - 2r^2 + 2r^4/(r^2-x^2)) / sqrt(a^2-x^2) dx, a^2 = r^2-Y^2,
// whose last term is atan(x Y / (r sqrt(a^2-x^2))) / (r Y). Corner outside: the strip beyond
// Xc = sqrt(r^2-Y^2) holds quarter discs of area pi rho^2 / 4 (times 2 for both z halves).
// w = sqrt(r^2 - X^2 - Y^2) is passed in (exactly 0 on the circle); the arcsines are written as
// asin(X/sqrt(r^2-Y^2)) = atan2(X, w) and asin(Y/sqrt(r^2-X^2)) = atan2(Y, w), which stay
// accurate where the corner approaches the circle (asin near 1 would lose half the digits).
double ball_quadrant_inside(double r, double X, double Y, double w) {
  if (X <= 0 || Y <= 0) return 0;
  const double a2 = std::max(0.0, r * r - Y * Y);
  const double asx = std::atan2(X, w);
  const double asy = std::atan2(Y, w);
  const double t1 = 0.5 * Y * (X * w + a2 * asx);
  const double t2 = (r * r * X - X * X * X / 3.0) * asy;
  const double t3 = (Y / 3.0) * ((0.5 * a2 - 2.0 * r * r) * asx - 0.5 * X * w) +
                    (2.0 * r * r * r / 3.0) * std::atan2(X * Y, r * w);
  return t1 + t2 - t3;
}

double ball_quadrant(double r, double X, double Y) {
  if (X <= 0 || Y <= 0) return 0;
  const double w2 = (r - X) * (r + X) - Y * Y;
  if (w2 >= 0) return ball_quadrant_inside(r, X, Y, std::sqrt(w2));
  const double xc = std::sqrt(std::max(0.0, (r - Y) * (r + Y)));
  auto P = [r](double x) { return r * r * x - x * x * x / 3.0; };  // int (r^2 - x^2) dx
  return ball_quadrant_inside(r, xc, Y, 0.0) + 0.5 * kPi * (P(X) - P(xc));
}

// Gauss-Legendre nodes/weights on [0, 1] (16 points), computed once by Newton iteration.
struct GaussLegendre {
  static constexpr int kN = 16;
  std::array<double, kN> t{}, w{};
  GaussLegendre() {
    for (int i = 0; i < kN; ++i) {
      double x = std::cos(kPi * (i + 0.75) / (kN + 0.5));
      double dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = x;
        for (int k = 2; k <= kN; ++k) {
          const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = kN * (x * p1 - p0) / (x * x - 1);
        const double dx = p1 / dp;
        x -= dx;
        if (std::fabs(dx) < 1e-16) break;
      }
      t[i] = 0.5 * (1 - x);
      w[i] = 1.0 / ((1 - x * x) * dp * dp);  // = 2/((1-x^2)P'^2) / 2 for [0,1]
    }
  }
};
const GaussLegendre& gauss_legendre() {
  static const GaussLegendre gl;
  return gl;
}

// Volume of the ball over [0,X] x [0,Y] with |z| <= h. For r <= h, the closed form above; else
// the two caps |z| > h are removed: 2 int_h^r A(sqrt(r^2-z^2), X, Y) dz with A the closed-form
// disc-quadrant area. The integrand has (z - z*)^{3/2} kinks where the disc radius equals X, Y or
// |(X, Y)|; the interval is split there and each piece mapped by z = u + (v-u)(3t^2-2t^3), which
// makes such endpoint terms analytic in t, then integrated by 16-point Gauss-Legendre (~1e-12).
double slab_ball_quadrant(double r, double h, double X, double Y) {
  const double full = ball_quadrant(r, X, Y);
  if (r <= h) return full;
  std::array<double, 5> br{h, r, r, r, r};
  int nb = 2;
  for (double b : {X, Y, std::sqrt(X * X + Y * Y)}) {
    if (b < r) {
      const double z = std::sqrt(r * r - b * b);
      if (z > h && z < r) br[nb++] = z;
    }
  }
  for (int i = 1; i < nb; ++i)  // insertion sort of <= 5 breakpoints
    for (int j = i; j > 0 && br[j] < br[j - 1]; --j) std::swap(br[j], br[j - 1]);
  const GaussLegendre& gl = gauss_legendre();
  double cap = 0;
  for (int k = 0; k + 1 < nb; ++k) {
    const double u = br[k], v = br[k + 1];
    if (v <= u) continue;
    double s = 0;
    for (int i = 0; i < GaussLegendre::kN; ++i) {
      const double t = gl.t[i];
      const double z = u + (v - u) * t * t * (3 - 2 * t);
      const double jac = 6 * (v - u) * t * (1 - t);
      s += gl.w[i] * jac * disc_quadrant(std::sqrt(std::max(0.0, r * r - z * z)), X, Y);
    }
    cap += s;
  }
  return full - 2 * cap;
}

// Signed, clamped ball corner function (odd in X and Y), as disc_corner.
double ball_corner(double r, double h, double X, double Y) {
  X = clampd(X, -r, r);
  Y = clampd(Y, -r, r);
  return sgn(X) * sgn(Y) * slab_ball_quadrant(r, h, std::fabs(X), std::fabs(Y));
}

// One axis of the window lattice: the distinct window edges and each window's edge indices.
struct Axis {
  int n = 0;                 // windows along the axis
  std::vector<double> e;     // distinct edges, ascending
  std::vector<int> lo, hi;   // window i covers cells [lo[i], hi[i])
};

Axis make_axis(double a, double b, double w, double s) {
  Axis ax;
  const double tol = 1e-9 * std::max(w, s);
  if (b - a < w - tol) return ax;
  ax.n = static_cast<int>(std::floor((b - a - w) / s + 1e-9)) + 1;
  std::vector<double> raw;
  raw.reserve(2 * ax.n);
  for (int i = 0; i < ax.n; ++i) {
    raw.push_back(a + i * s);
    raw.push_back(a + i * s + w);
  }
  std::sort(raw.begin(), raw.end());
  for (double v : raw)
    if (ax.e.empty() || v - ax.e.back() > tol) ax.e.push_back(v);
  auto index_of = [&](double v) {
    auto it = std::lower_bound(ax.e.begin(), ax.e.end(), v - tol);
    return static_cast<int>(it - ax.e.begin());
  };
  ax.lo.resize(ax.n);
  ax.hi.resize(ax.n);
  for (int i = 0; i < ax.n; ++i) {
    ax.lo[i] = index_of(a + i * s);
    ax.hi[i] = index_of(a + i * s + w);
  }
  return ax;
}

// Cells overlapped by [c - r, c + r]: k in [k0, k1] (empty if k0 > k1).
void cell_range(const Axis& ax, double c, double r, int& k0, int& k1) {
  const int nc = static_cast<int>(ax.e.size()) - 1;
  k0 = static_cast<int>(std::upper_bound(ax.e.begin(), ax.e.end(), c - r) - ax.e.begin()) - 1;
  k1 = static_cast<int>(std::lower_bound(ax.e.begin(), ax.e.end(), c + r) - ax.e.begin()) - 1;
  k0 = std::max(k0, 0);
  k1 = std::min(k1, nc - 1);
}

// Cell holding point c (half-open [e_k, e_{k+1})), or -1.
int cell_of(const Axis& ax, double c) {
  const int k = static_cast<int>(std::upper_bound(ax.e.begin(), ax.e.end(), c) - ax.e.begin()) - 1;
  return (k >= 0 && k < static_cast<int>(ax.e.size()) - 1) ? k : -1;
}

// Summed-area table over a cell field (ncy x ncx) and window sums.
struct Summed {
  int ncx = 0;
  std::vector<double> p;  // (ncy+1) x (ncx+1)
  Summed(const std::vector<double>& cells, int nx, int ny) : ncx(nx) {
    p.assign(static_cast<std::size_t>(ny + 1) * (nx + 1), 0.0);
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        p[(j + 1) * (nx + 1) + i + 1] = cells[static_cast<std::size_t>(j) * nx + i] +
                                        p[j * (nx + 1) + i + 1] + p[(j + 1) * (nx + 1) + i] -
                                        p[j * (nx + 1) + i];
  }
  double sum(int x0, int x1, int y0, int y1) const {
    const int w = ncx + 1;
    return p[y1 * w + x1] - p[y0 * w + x1] - p[y1 * w + x0] + p[y0 * w + x0];
  }
};

struct Lattice {
  Axis ax, ay;
  int ncx = 0, ncy = 0;
};

Lattice make_lattice(const WindowSpec& spec) {
  if (!(spec.size > 0) || !(spec.stride > 0))
    throw std::invalid_argument("WindowSpec: size and stride must be > 0");
  Lattice L;
  L.ax = make_axis(spec.bounds.x0, spec.bounds.x1, spec.size, spec.stride);
  L.ay = make_axis(spec.bounds.y0, spec.bounds.y1, spec.size, spec.stride);
  L.ncx = std::max(0, static_cast<int>(L.ax.e.size()) - 1);
  L.ncy = std::max(0, static_cast<int>(L.ay.e.size()) - 1);
  return L;
}

Grid empty_grid(const WindowSpec& spec, const Lattice& L) {
  Grid g;
  g.nx = (L.ax.n > 0 && L.ay.n > 0) ? L.ax.n : 0;
  g.ny = (L.ax.n > 0 && L.ay.n > 0) ? L.ay.n : 0;
  g.origin_x = spec.bounds.x0 + 0.5 * spec.size;
  g.origin_y = spec.bounds.y0 + 0.5 * spec.size;
  g.spacing_x = g.spacing_y = spec.stride;
  g.window_x = g.window_y = spec.size;
  g.values.assign(static_cast<std::size_t>(g.nx) * g.ny, 0.0);
  g.counts.assign(g.values.size(), 0);
  return g;
}

// Centre counts and sums of q per window.
void centre_sums(const Frame& f, const std::vector<double>* q, const Lattice& L,
                 std::vector<double>& cnt_cells, std::vector<double>& sum_cells) {
  cnt_cells.assign(static_cast<std::size_t>(L.ncx) * L.ncy, 0.0);
  sum_cells.assign(cnt_cells.size(), 0.0);
  for (std::size_t g = 0; g < f.size(); ++g) {
    const int kx = cell_of(L.ax, f.x[g]), ky = cell_of(L.ay, f.y[g]);
    if (kx < 0 || ky < 0) continue;
    const std::size_t c = static_cast<std::size_t>(ky) * L.ncx + kx;
    cnt_cells[c] += 1;
    if (q) sum_cells[c] += (*q)[g];
  }
}

void fill_counts(Grid& grid, const Lattice& L, const Summed& cnt) {
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i)
      grid.counts[static_cast<std::size_t>(j) * grid.nx + i] = static_cast<int>(std::lround(
          cnt.sum(L.ax.lo[i], L.ax.hi[i], L.ay.lo[j], L.ay.hi[j])));
}

// Split each grain's solid measure over the cells (corner(r, X, Y) is the signed corner
// function relative to the grain centre) and return the void ratio grid.
template <class Corner>
Grid void_ratio_impl(const Frame& f, const WindowSpec& spec, double window_measure,
                     Corner corner) {
  const Lattice L = make_lattice(spec);
  Grid grid = empty_grid(spec, L);
  if (grid.nx == 0) return grid;
  std::vector<double> solid(static_cast<std::size_t>(L.ncx) * L.ncy, 0.0);
  std::vector<double> Q;
  std::vector<double> X, Y;
  for (std::size_t g = 0; g < f.size(); ++g) {
    const double cx = f.x[g], cy = f.y[g], r = f.r[g];
    if (!(r > 0)) continue;
    int kx0, kx1, ky0, ky1;
    cell_range(L.ax, cx, r, kx0, kx1);
    cell_range(L.ay, cy, r, ky0, ky1);
    if (kx0 > kx1 || ky0 > ky1) continue;
    const int mx = kx1 - kx0 + 2, my = ky1 - ky0 + 2;  // corner coordinates per axis
    X.resize(mx);
    Y.resize(my);
    for (int a = 0; a < mx; ++a) X[a] = clampd(L.ax.e[kx0 + a] - cx, -r, r);
    for (int b = 0; b < my; ++b) Y[b] = clampd(L.ay.e[ky0 + b] - cy, -r, r);
    Q.resize(static_cast<std::size_t>(mx) * my);
    for (int b = 0; b < my; ++b)
      for (int a = 0; a < mx; ++a) {
        // corners on a clamped (outer) coordinate of both axes share values; still cheap
        Q[b * mx + a] = corner(r, X[a], Y[b]);
      }
    for (int b = 0; b + 1 < my; ++b)
      for (int a = 0; a + 1 < mx; ++a) {
        const double v = Q[(b + 1) * mx + a + 1] - Q[b * mx + a + 1] - Q[(b + 1) * mx + a] +
                         Q[b * mx + a];
        if (v > 0) solid[static_cast<std::size_t>(ky0 + b) * L.ncx + kx0 + a] += v;
      }
  }
  const Summed S(solid, L.ncx, L.ncy);
  std::vector<double> cnt, unused;
  centre_sums(f, nullptr, L, cnt, unused);
  fill_counts(grid, L, Summed(cnt, L.ncx, L.ncy));
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const double vs = S.sum(L.ax.lo[i], L.ax.hi[i], L.ay.lo[j], L.ay.hi[j]);
      grid.at(i, j) = vs > 0 ? (window_measure - vs) / vs : 0.0;
    }
  return grid;
}

}  // namespace

WindowSpec paper_windows(const Rect& bounds, double d50) {
  WindowSpec s;
  s.bounds = bounds;
  s.size = 5 * d50;
  s.stride = d50;
  return s;
}

Rect grain_bounds(const Frame& f) {
  Rect b;
  if (f.size() == 0) return b;
  b.x0 = b.y0 = 1e300;
  b.x1 = b.y1 = -1e300;
  for (std::size_t i = 0; i < f.size(); ++i) {
    b.x0 = std::min(b.x0, f.x[i] - f.r[i]);
    b.x1 = std::max(b.x1, f.x[i] + f.r[i]);
    b.y0 = std::min(b.y0, f.y[i] - f.r[i]);
    b.y1 = std::max(b.y1, f.y[i] + f.r[i]);
  }
  return b;
}

double median_diameter(const Frame& f) {
  const std::size_t n = f.size();
  if (n == 0) return 0;
  std::vector<std::size_t> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return f.r[a] < f.r[b]; });
  double total = 0;
  for (double r : f.r) total += r * r * r;
  double acc = 0;
  for (std::size_t k : idx) {
    acc += f.r[k] * f.r[k] * f.r[k];
    if (acc >= 0.5 * total) return 2 * f.r[k];
  }
  return 2 * f.r[idx.back()];
}

double disc_rect_area(double cx, double cy, double r, double x0, double x1, double y0,
                      double y1) {
  if (!(r > 0) || x1 <= x0 || y1 <= y0) return 0;
  const double a0 = x0 - cx, a1 = x1 - cx, b0 = y0 - cy, b1 = y1 - cy;
  return disc_corner(r, a1, b1) - disc_corner(r, a0, b1) - disc_corner(r, a1, b0) +
         disc_corner(r, a0, b0);
}

double sphere_box_volume(double cx, double cy, double r, double x0, double x1, double y0,
                         double y1, double h) {
  if (!(r > 0) || !(h > 0) || x1 <= x0 || y1 <= y0) return 0;
  const double a0 = x0 - cx, a1 = x1 - cx, b0 = y0 - cy, b1 = y1 - cy;
  return ball_corner(r, h, a1, b1) - ball_corner(r, h, a0, b1) - ball_corner(r, h, a1, b0) +
         ball_corner(r, h, a0, b0);
}

Grid void_ratio_grid(const Frame& f, const WindowSpec& spec) {
  const double D = f.layer_depth;
  if (!(D > 0)) throw std::invalid_argument("void_ratio_grid: Frame.layer_depth must be > 0");
  const double h = 0.5 * D;
  return void_ratio_impl(f, spec, spec.size * spec.size * D,
                         [h](double r, double X, double Y) { return ball_corner(r, h, X, Y); });
}

Grid void_ratio_grid_2d(const Frame& f, const WindowSpec& spec) {
  return void_ratio_impl(f, spec, spec.size * spec.size,
                         [](double r, double X, double Y) { return disc_corner(r, X, Y); });
}

Grid window_mean(const Frame& f, const std::vector<double>& q, const WindowSpec& spec) {
  if (q.size() != f.size()) throw std::invalid_argument("window_mean: q must have n entries");
  const Lattice L = make_lattice(spec);
  Grid grid = empty_grid(spec, L);
  if (grid.nx == 0) return grid;
  std::vector<double> cnt, sum;
  centre_sums(f, &q, L, cnt, sum);
  const Summed C(cnt, L.ncx, L.ncy), S(sum, L.ncx, L.ncy);
  fill_counts(grid, L, C);
  for (int j = 0; j < grid.ny; ++j)
    for (int i = 0; i < grid.nx; ++i) {
      const int c = grid.count(i, j);
      grid.at(i, j) =
          c > 0 ? S.sum(L.ax.lo[i], L.ax.hi[i], L.ay.lo[j], L.ay.hi[j]) / c : 0.0;
    }
  return grid;
}

Grid rotation_grid(const Frame& f, const WindowSpec& spec) {
  return window_mean(f, f.omega_deg, spec);
}

}  // namespace dem
