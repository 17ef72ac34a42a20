// analysis_grid_test.cc: window void ratios and rotations against closed-form answers.
#include "core/analysis_grid.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

namespace dem {
namespace {

constexpr double kPi = 3.14159265358979323846;

void add_grain(Frame& f, double x, double y, double r, double omega = 0) {
  f.id.push_back(static_cast<uint32_t>(f.x.size()));
  f.x.push_back(x);
  f.y.push_back(y);
  f.r.push_back(r);
  f.vx.push_back(0);
  f.vy.push_back(0);
  f.omega_deg.push_back(omega);
  f.dx.push_back(0);
  f.dy.push_back(0);
}

// brute-force reference: composite midpoint in x of the closed-form-free cross-section,
// Simpson in y -- only used with a fine resolution to check the closed forms to ~1e-7.
double brute_sphere_box(double cx, double cy, double r, double x0, double x1, double y0,
                        double y1, double h, int n = 1500) {
  double v = 0;
  const double ax = std::max(x0, cx - r), bx = std::min(x1, cx + r);
  const double ay = std::max(y0, cy - r), by = std::min(y1, cy + r);
  if (bx <= ax || by <= ay) return 0;
  const double dx = (bx - ax) / n, dy = (by - ay) / n;
  for (int i = 0; i < n; ++i) {
    const double x = ax + (i + 0.5) * dx;
    for (int j = 0; j < n; ++j) {
      const double y = ay + (j + 0.5) * dy;
      const double s = r * r - (x - cx) * (x - cx) - (y - cy) * (y - cy);
      if (s > 0) v += 2 * std::min(h, std::sqrt(s));
    }
  }
  return v * dx * dy;
}

TEST(AnalysisGrid, DiscRectAreaClosedForms) {
  const double r = 1.0;
  // whole disc, half disc (edge through the centre), quarter disc (corner at the centre)
  EXPECT_NEAR(disc_rect_area(0, 0, r, -2, 2, -2, 2), kPi, 1e-14);
  EXPECT_NEAR(disc_rect_area(0, 0, r, 0, 2, -2, 2), kPi / 2, 1e-14);
  EXPECT_NEAR(disc_rect_area(0, 0, r, 0, 2, 0, 2), kPi / 4, 1e-14);
  // circular segment beyond x = 0.5: r^2 acos(d/r) - d sqrt(r^2 - d^2)
  EXPECT_NEAR(disc_rect_area(0, 0, r, 0.5, 3, -3, 3), std::acos(0.5) - 0.5 * std::sqrt(0.75),
              1e-14);
  // small square wholly inside
  EXPECT_NEAR(disc_rect_area(0.1, 0.2, r, -0.3, 0.2, -0.1, 0.4), 0.5 * 0.5, 1e-14);
  EXPECT_EQ(disc_rect_area(0, 0, r, 2, 3, 2, 3), 0.0);
}

TEST(AnalysisGrid, SphereBoxVolumeClosedForms) {
  const double r = 1.0, V = 4.0 / 3.0 * kPi;
  EXPECT_NEAR(sphere_box_volume(0, 0, r, -2, 2, -2, 2, 1.0), V, 1e-13);
  EXPECT_NEAR(sphere_box_volume(0, 0, r, 0, 2, -2, 2, 1.0), V / 2, 1e-13);  // half
  EXPECT_NEAR(sphere_box_volume(0, 0, r, 0, 2, 0, 2, 1.0), V / 4, 1e-13);   // quarter
  // cap beyond x = d: pi (r-d)^2 (2r+d)/3
  const double d = 0.3;
  EXPECT_NEAR(sphere_box_volume(0, 0, r, d, 3, -3, 3, 1.0),
              kPi * (r - d) * (r - d) * (2 * r + d) / 3, 1e-13);
  // caps at every offset, including near-tangent ones (conditioning of the closed form)
  for (double y0 : {0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 0.97}) {
    const double cap = kPi * (1 - y0) * (1 - y0) * (2 + y0) / 3;
    EXPECT_NEAR(sphere_box_volume(0, 0, r, -5, 5, y0, 5, 2.0), cap, 1e-13);
    EXPECT_NEAR(sphere_box_volume(0, 0, r, -5, y0 * 0.6, -y0 * 0.8, 5, 2.0) +
                    sphere_box_volume(0, 0, r, y0 * 0.6, 5, -y0 * 0.8, 5, 2.0),
                sphere_box_volume(0, 0, r, -5, 5, -y0 * 0.8, 5, 2.0), 1e-13);
  }
  // slab |z| <= h cut from the whole ball: V - 2 caps of height r - h
  const double h = 0.6, c = r - h;
  EXPECT_NEAR(sphere_box_volume(0, 0, r, -2, 2, -2, 2, h), V - 2 * kPi * c * c * (3 * r - c) / 3,
              1e-11);
}

TEST(AnalysisGrid, SphereBoxVolumeMatchesBruteForce) {
  // general corner cuts, with and without the slab clip (brute force error ~1e-6 relative)
  struct Case { double cx, cy, r, x0, x1, y0, y1, h; };
  const Case cases[] = {{0.1, -0.2, 1.0, -0.3, 0.5, 0.2, 2.0, 2.0},
                        {0.0, 0.0, 1.0, 0.4, 0.9, -0.6, 0.35, 2.0},
                        {0.2, 0.1, 1.0, -0.3, 0.5, 0.2, 2.0, 0.55},
                        {0.0, 0.0, 1.0, -0.75, 0.1, -0.2, 0.6, 0.7}};
  for (const Case& k : cases) {
    const double exact = sphere_box_volume(k.cx, k.cy, k.r, k.x0, k.x1, k.y0, k.y1, k.h);
    const double ref = brute_sphere_box(k.cx, k.cy, k.r, k.x0, k.x1, k.y0, k.y1, k.h);
    EXPECT_NEAR(exact, ref, 2e-5 * ref);
  }
  // additivity (exactness of the split): two halves sum to the whole to 1e-12
  for (double h : {2.0, 0.6}) {
    const double whole = sphere_box_volume(0.13, 0.07, 1.0, -3, 3, -3, 3, h);
    double parts = 0;
    const double ex[] = {-3, -0.41, 0.2, 0.77, 3}, ey[] = {-3, -0.5, 0.33, 3};
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 3; ++j)
        parts += sphere_box_volume(0.13, 0.07, 1.0, ex[i], ex[i + 1], ey[j], ey[j + 1], h);
    EXPECT_NEAR(parts, whole, 1e-12 * whole);
  }
}

// square lattice of equal spheres, spacing 2r, layer depth 2r, windows covering whole cells:
// e = (4r^2 2r - 4/3 pi r^3) / (4/3 pi r^3) = 6/pi - 1 in every window (to 1e-12).
TEST(AnalysisGrid, SquareLatticeVoidRatio) {
  const double r = 0.5e-3;
  Frame f;
  f.layer_depth = 2 * r;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 20; ++j) add_grain(f, (2 * i + 1) * r, (2 * j + 1) * r, r);
  WindowSpec spec;
  spec.bounds = {0, 0, 60 * r, 40 * r};
  spec.size = 10 * r;  // five cells
  spec.stride = 2 * r;
  const Grid g = void_ratio_grid(f, spec);
  ASSERT_EQ(g.nx, 26);
  ASSERT_EQ(g.ny, 16);
  for (std::size_t k = 0; k < g.size(); ++k) {
    EXPECT_NEAR(g.values[k], 6 / kPi - 1, 1e-12);
    EXPECT_EQ(g.counts[k], 25);
  }
  // 2D: e = (4 r^2 - pi r^2) / (pi r^2) = 4/pi - 1
  const Grid g2 = void_ratio_grid_2d(f, spec);
  for (double v : g2.values) EXPECT_NEAR(v, 4 / kPi - 1, 1e-12);
  // windows offset by half a cell cut every sphere at its centre; still exact
  spec.bounds = {r, r, 59 * r, 39 * r};
  const Grid g3 = void_ratio_grid(f, spec);
  for (double v : g3.values) EXPECT_NEAR(v, 6 / kPi - 1, 1e-12);
  // a stride that is not a divisor of the window (merged edge lattice) is still exact
  spec.bounds = {0, 0, 60 * r, 40 * r};
  spec.stride = 1.5 * r;
  spec.size = 8 * r;
  const Grid g4 = void_ratio_grid(f, spec);
  for (int j = 0; j < g4.ny; ++j)
    for (int i = 0; i < g4.nx; ++i) {
      double vs = 0;
      const double a = i * 1.5 * r, c = j * 1.5 * r;
      for (std::size_t k = 0; k < f.size(); ++k)
        vs += sphere_box_volume(f.x[k], f.y[k], r, a, a + 8 * r, c, c + 8 * r, r);
      EXPECT_NEAR(g4.at(i, j), (64 * r * r * 2 * r - vs) / vs, 1e-10);
    }
}

TEST(AnalysisGrid, HalfSphereAtWindowEdge) {
  // one sphere whose centre lies on the window's left edge contributes half its volume
  const double r = 1e-3;
  Frame f;
  f.layer_depth = 2 * r;
  add_grain(f, 0.0, 2.5 * r, r);
  WindowSpec spec{{0, 0, 5 * r, 5 * r}, 5 * r, r};
  const Grid g = void_ratio_grid(f, spec);
  ASSERT_EQ(g.size(), 1u);
  const double vs = 0.5 * 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(g.values[0], (25 * r * r * 2 * r - vs) / vs, 1e-12);
  EXPECT_EQ(g.counts[0], 1);  // half-open window: a centre on the left edge counts
}

TEST(AnalysisGrid, RotationWindowsAverageAndEmptySentinel) {
  Frame f;
  // grains at cell centres with omega = column index; 3 x 3 windows of 2 x 2 cells
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) add_grain(f, i + 0.5, j + 0.5, 0.4, 10.0 * i);
  WindowSpec spec{{0, 0, 6, 4}, 2, 1};
  const Grid g = rotation_grid(f, spec);
  ASSERT_EQ(g.nx, 5);
  ASSERT_EQ(g.ny, 3);
  EXPECT_DOUBLE_EQ(g.origin_x, 1.0);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(g.count(i, j), 4);
      EXPECT_NEAR(g.at(i, j), 10.0 * i + 5.0, 1e-12);  // mean of columns i and i+1
    }
    EXPECT_EQ(g.count(3, j), 2);
    EXPECT_NEAR(g.at(3, j), 30.0, 1e-12);
    EXPECT_EQ(g.count(4, j), 0);  // empty window: count 0, value 0, never NaN
    EXPECT_EQ(g.at(4, j), 0.0);
  }
  const Grid e = void_ratio_grid_2d(f, spec);
  for (double v : e.values) EXPECT_FALSE(std::isnan(v));
}

TEST(AnalysisGrid, MedianDiameterAndBounds) {
  Frame f;
  add_grain(f, 0, 0, 1.0);
  add_grain(f, 5, 0, 2.0);
  add_grain(f, 0, 3, 0.5);
  EXPECT_DOUBLE_EQ(median_diameter(f), 4.0);  // the large grain holds most volume
  const Rect b = grain_bounds(f);
  EXPECT_DOUBLE_EQ(b.x0, -1.0);
  EXPECT_DOUBLE_EQ(b.x1, 7.0);
  EXPECT_DOUBLE_EQ(b.y1, 3.5);
}

// 62,600 grains, 80 x 40 windows: must take well under a second (checked loosely at 1.5 s to
// tolerate a loaded machine; typical ~0.1 s).
TEST(AnalysisGrid, PerformanceLargeBody) {
  const double d50 = 1e-3;
  Frame f;
  f.layer_depth = d50;  // half the grains exceed the layer and are clipped (worst case)
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0, 0.4), uy(0, 0.2), ur(0.25e-3, 0.75e-3);
  for (int k = 0; k < 62600; ++k) add_grain(f, ux(rng), uy(rng), ur(rng), 0);
  WindowSpec spec{{0, 0, 0.4, 0.2}, 5 * d50, 0.4 / 84};  // 80 windows across
  spec.stride = (0.4 - 5 * d50) / 79;
  spec.size = 5 * d50;
  const auto t0 = std::chrono::steady_clock::now();
  const Grid g = void_ratio_grid(f, spec);
  const Grid w = rotation_grid(f, spec);
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(g.nx, 80);
  EXPECT_LT(s, 1.5);
  RecordProperty("seconds", std::to_string(s));
  std::printf("void ratio + rotation grid %dx%d, %zu grains: %.3f s\n", g.nx, g.ny, f.size(), s);
}

}  // namespace
}  // namespace dem
