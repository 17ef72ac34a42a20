// analysis_shear_test.cc: shear-zone geometry recovered from synthetic omega^c fields.
#include "core/analysis_shear.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

namespace dem {
namespace {

constexpr double kRad = 3.14159265358979323846 / 180.0;

// A window field like rotation_grid's over a 0.4 x 0.2 m body (wall at x = 0), d50 = 1 mm:
// windows 5 mm, stride 1 mm, values from f(x, y).
Grid synthetic(const std::function<double(double, double)>& f) {
  Grid g;
  g.nx = 396;
  g.ny = 196;
  g.origin_x = g.origin_y = 0.0025;
  g.spacing_x = g.spacing_y = 0.001;
  g.window_x = g.window_y = 0.005;
  g.values.resize(g.nx * g.ny);
  g.counts.assign(g.nx * g.ny, 25);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) g.at(i, j) = f(g.x(i), g.y(j));
  return g;
}

// signed distance of (x, y) from the line through (x0, y0) with direction angle a
double dist(double x, double y, double x0, double y0, double a) {
  return -(x - x0) * std::sin(a) + (y - y0) * std::cos(a);
}

// Straight band from the wall bottom at beta = 40 deg, thickness 20 mm, plateau 30 deg:
// inclination within 2 deg (three estimates), thickness within 10 %.
TEST(AnalysisShear, StraightBandAngleAndThickness) {
  const double beta = 40 * kRad, t = 0.020;
  const Grid g = synthetic([&](double x, double y) {
    return std::fabs(dist(x, y, 0, 0, beta)) < t / 2 ? 30.0 : 0.5;
  });
  ShearZoneParams p;
  const CurvedZone z = find_curved_zone(g, p);
  ASSERT_TRUE(z.found);
  EXPECT_TRUE(z.reaches_surface);
  EXPECT_NEAR(z.chord_inclination_deg, 40, 2);
  EXPECT_NEAR(z.fit_inclination_deg, 40, 2);
  EXPECT_NEAR(z.mean_local_inclination_deg, 40, 2);
  EXPECT_NEAR(z.thickness, t, 0.1 * t);
  EXPECT_NEAR(z.thickness_median, t, 0.1 * t);
  EXPECT_GT(z.thickness_samples, 50);
  const RadialZone r = find_radial_zone(g, p);
  EXPECT_FALSE(r.found);
}

// Parabolic profile across the band (as the paper's Fig. 6a), with noise; the |omega| > 5 deg
// width of 60 (1 - (2d/t)^2) is t sqrt(1 - 5/60).
TEST(AnalysisShear, ParabolicNoisyBand) {
  const double beta = 35 * kRad, t = 0.030;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 1.0);
  const Grid g = synthetic([&](double x, double y) {
    const double d = dist(x, y, 0, 0, beta) / (t / 2);
    return (std::fabs(d) < 1 ? 60 * (1 - d * d) : 0.0) + noise(rng);
  });
  const CurvedZone z = find_curved_zone(g, ShearZoneParams{});
  ASSERT_TRUE(z.found);
  EXPECT_NEAR(z.chord_inclination_deg, 35, 2);
  EXPECT_NEAR(z.fit_inclination_deg, 35, 2);
  const double w = t * std::sqrt(1 - 5.0 / 60.0);
  EXPECT_NEAR(z.thickness_median, w, 0.1 * w);
  EXPECT_NEAR(z.thickness, w, 0.1 * w);
}

// Curved zone plus a radial zone from the wall top at 35 deg to the vertical (they cross):
// both inclinations within 2 deg; the curved thickness median within 10 %.
TEST(AnalysisShear, CurvedAndRadialZones) {
  const double beta = 40 * kRad, psi = 35 * kRad, t = 0.016;
  const double a_radial = -(90 * kRad - psi);  // direction angle of the radial line
  const Grid g = synthetic([&](double x, double y) {
    double v = 0;
    if (std::fabs(dist(x, y, 0, 0, beta)) < t / 2) v = 40;
    if (std::fabs(dist(x, y, 0, 0.2, a_radial)) < t / 2) v = -25;  // sign does not matter
    return v;
  });
  ShearZoneParams p;
  const ShearZones zs = find_shear_zones(g, p);
  ASSERT_TRUE(zs.curved.found);
  EXPECT_NEAR(zs.curved.chord_inclination_deg, 40, 2);
  EXPECT_NEAR(zs.curved.thickness_median, t, 0.1 * t);
  ASSERT_TRUE(zs.radial.found);
  EXPECT_NEAR(zs.radial.inclination_to_vertical_deg, 35, 2);
  EXPECT_NEAR(zs.radial.thickness, t, 0.15 * t);
}

// Wall on the right (body at x < wall_x): mirrored band is found the same way.
TEST(AnalysisShear, MirroredBody) {
  const double beta = 40 * kRad, t = 0.020;
  const Grid g = synthetic([&](double x, double y) {
    return std::fabs(dist(0.4 - x, y, 0, 0, beta)) < t / 2 ? 20.0 : 0.0;
  });
  ShearZoneParams p;
  p.wall_x = 0.4;
  p.side = -1;
  const CurvedZone z = find_curved_zone(g, p);
  ASSERT_TRUE(z.found);
  EXPECT_NEAR(z.chord_inclination_deg, 40, 2);
  EXPECT_NEAR(z.thickness, t, 0.1 * t);
}

TEST(AnalysisShear, NoShearAnywhere) {
  const Grid g = synthetic([](double, double) { return 1.0; });
  const ShearZones zs = find_shear_zones(g, ShearZoneParams{});
  EXPECT_FALSE(zs.curved.found);
  EXPECT_FALSE(zs.radial.found);
}

TEST(AnalysisShear, CountInShear) {
  Frame f;
  f.omega_deg = {0, 4.9, 5.1, -6, 70, -3};
  EXPECT_EQ(count_in_shear(f), 3);
  EXPECT_EQ(count_in_shear(f, 50), 1);
}

}  // namespace
}  // namespace dem
