// analysis_vortex_test.cc: fluctuations and Gamma2 vortex detection on synthetic fields.
#include "core/analysis_vortex.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

namespace dem {
namespace {

constexpr double kD50 = 2e-3;

// grains on a jittered square lattice (spacing d50) over a W x H body, displacement d(x, y)
Frame body(double W, double H, const std::function<void(double, double, double&, double&)>& d,
           double noise, unsigned seed) {
  Frame f;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jit(-0.2 * kD50, 0.2 * kD50);
  std::normal_distribution<double> nz(0, 1);
  for (double y = 0.5 * kD50; y < H; y += kD50)
    for (double x = 0.5 * kD50; x < W; x += kD50) {
      const double px = x + jit(rng), py = y + jit(rng);
      double dx, dy;
      d(px, py, dx, dy);
      f.x.push_back(px);
      f.y.push_back(py);
      f.r.push_back(0.5 * kD50);
      f.dx.push_back(dx + noise * nz(rng));
      f.dy.push_back(dy + noise * nz(rng));
      f.omega_deg.push_back(0);
    }
  return f;
}

// Rankine vortex of core radius a: solid-body rotation (rate w, anticlockwise if w > 0) inside,
// w a^2 / r outside.
void rankine(double x, double y, double x0, double y0, double a, double w, double& dx,
             double& dy) {
  const double ex = x - x0, ey = y - y0, r2 = ex * ex + ey * ey;
  const double k = r2 <= a * a ? w : w * a * a / r2;
  dx = -k * ey;
  dy = k * ex;
}

VortexParams params() {
  VortexParams p;
  p.d50 = kD50;
  return p;
}

TEST(AnalysisVortex, GlobalMeanFluctuations) {
  Frame f;
  f.x = {0, 1, 2};
  f.y = {0, 0, 0};
  f.r = {0.1, 0.1, 0.1};
  f.dx = {1, 2, 6};
  f.dy = {0, 3, 0};
  const Fluctuations u = displacement_fluctuations(f);
  EXPECT_DOUBLE_EQ(u.mean_dx, 3);
  EXPECT_DOUBLE_EQ(u.mean_dy, 1);
  EXPECT_DOUBLE_EQ(u.ux[0], -2);
  EXPECT_DOUBLE_EQ(u.uy[1], 2);
}

TEST(AnalysisVortex, LocalAffineRemovesAffineField) {
  // d = a + B x (a rotation plus a shear plus a translation) is affine: zero fluctuation
  const Frame f = body(0.04, 0.03, [](double x, double y, double& dx, double& dy) {
    dx = 1e-4 + 0.01 * x + 0.03 * y;
    dy = -2e-4 - 0.02 * x + 0.005 * y;
  }, 0, 1);
  const Fluctuations u = displacement_fluctuations(f, FluctuationMode::kLocalAffine, 3 * kD50);
  for (std::size_t g = 0; g < f.size(); ++g) {
    EXPECT_NEAR(u.ux[g], 0, 1e-15);
    EXPECT_NEAR(u.uy[g], 0, 1e-15);
  }
}

// One anticlockwise vortex (core radius 6 d50) plus 5 % noise: exactly one vortex, centre
// within 1 d50, anticlockwise, diameter of the order of the core.
TEST(AnalysisVortex, OneVortexFound) {
  const double x0 = 0.061, y0 = 0.043, a = 6 * kD50, w = 0.01;
  const double noise = 0.05 * w * a;
  const Frame f = body(0.12, 0.08, [&](double x, double y, double& dx, double& dy) {
    rankine(x, y, x0, y0, a, w, dx, dy);
    dx += 3e-5;  // background translation
  }, noise, 2);
  const VortexField v = find_vortices(f, params());
  ASSERT_EQ(v.vortices.size(), 1u);
  const Vortex& c = v.vortices[0];
  EXPECT_LT(std::hypot(c.x - x0, c.y - y0), kD50);
  EXPECT_EQ(c.sense, +1);
  EXPECT_GT(c.circulation, 0);
  EXPECT_GT(c.diameter, a);
  EXPECT_LT(c.diameter, 4 * a);
  // the same vortex turned clockwise
  const Frame g = body(0.12, 0.08, [&](double x, double y, double& dx, double& dy) {
    rankine(x, y, x0, y0, a, -w, dx, dy);
  }, noise, 3);
  const VortexField vg = find_vortices(g, params());
  ASSERT_EQ(vg.vortices.size(), 1u);
  EXPECT_EQ(vg.vortices[0].sense, -1);
  EXPECT_LT(std::hypot(vg.vortices[0].x - x0, vg.vortices[0].y - y0), kD50);
}

TEST(AnalysisVortex, UniformTranslationHasNone) {
  const Frame f = body(0.12, 0.08, [](double, double, double& dx, double& dy) {
    dx = 1e-4;
    dy = -3e-5;
  }, 0, 4);
  const VortexField v = find_vortices(f, params());
  EXPECT_TRUE(v.vortices.empty());
  // a uniform simple shear (no rotation-dominated region either)
  const Frame s = body(0.12, 0.08, [](double, double y, double& dx, double& dy) {
    dx = 0.01 * y;
    dy = 0;
  }, 0, 5);
  EXPECT_TRUE(find_vortices(s, params()).vortices.empty());
}

TEST(AnalysisVortex, TwoVorticesOppositeSense) {
  const double a = 5 * kD50, w = 0.01;
  const double xa = 0.035, xb = 0.085, yc = 0.04;
  const Frame f = body(0.12, 0.08, [&](double x, double y, double& dx, double& dy) {
    double ax, ay, bx, by;
    rankine(x, y, xa, yc, a, w, ax, ay);
    rankine(x, y, xb, yc, a, -w, bx, by);
    dx = ax + bx;
    dy = ay + by;
  }, 0.03 * w * a, 6);
  const VortexField v = find_vortices(f, params());
  ASSERT_EQ(v.vortices.size(), 2u);
  EXPECT_EQ(v.count(+1), 1);
  EXPECT_EQ(v.count(-1), 1);
  for (const Vortex& c : v.vortices) {
    const double xe = c.sense > 0 ? xa : xb;
    EXPECT_LT(std::hypot(c.x - xe, c.y - yc), kD50);
  }
}

}  // namespace
}  // namespace dem
