// analysis_shear_test.cc: shear-zone geometry recovered from synthetic omega^c fields, by the
// scans from the wall (analysis_shear.h) and by the ridge finder (analysis_zones.h); the
// estimates on the real validation runs are printed by bench/shear_real_frames.cc.
#include "core/analysis_shear.h"
#include "core/analysis_zones.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <string>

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

// The real runs' geometry: d50 = 5 mm, a 0.4 x 0.18 m body (wall at x = 0, bottom at y = 0),
// windows 5 d50 moved by d50. Grain-scale noise (iid N(0, grain_sd) on a d50 lattice) is averaged
// over each window like rotation_grid does, giving smooth noise of sd grain_sd / 5 in omega^c,
// and added to f(x, y).
constexpr double kD = 0.005, kL = 0.4, kH = 0.18;
Grid synthetic5(const std::function<double(double, double)>& f, double grain_sd, unsigned seed) {
  Grid g;
  g.window_x = g.window_y = 5 * kD;
  g.spacing_x = g.spacing_y = kD;
  g.nx = static_cast<int>(std::lround((kL - 5 * kD) / kD)) + 1;
  g.ny = static_cast<int>(std::lround((kH - 5 * kD) / kD)) + 1;
  g.origin_x = g.origin_y = 2.5 * kD;
  g.values.assign(g.nx * g.ny, 0.0);
  g.counts.assign(g.nx * g.ny, 25);
  const int cx = g.nx + 4, cy = g.ny + 4;
  std::vector<double> cell(cx * cy);
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd(0, grain_sd);
  for (double& c : cell) c = nd(rng);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      double s = 0;
      for (int b = 0; b < 5; ++b)
        for (int a = 0; a < 5; ++a) s += cell[(j + b) * cx + i + a];
      g.at(i, j) = f(g.x(i), g.y(j)) + s / 25;
    }
  return g;
}

// signed distance of (x, y) from the line through (x0, y0) with direction angle a
double dist(double x, double y, double x0, double y0, double a) {
  return -(x - x0) * std::sin(a) + (y - y0) * std::cos(a);
}

// Parabolic band profile of peak A whose part above 5 deg is t wide (paper Fig. 6a's shape).
double band(double d, double t, double A) {
  const double T = t / std::sqrt(1 - 5.0 / A);
  const double u = 2 * d / T;
  return std::fabs(u) < 1 ? A * (1 - u * u) : 0.0;
}

// The decoys of the real fields: the thin layer sheared by the bottom row of fixed grains (in
// the window rows touching it) and a radial band from the wall top at psi to the vertical,
// 5 d50 thick, of sign `rsign`, ending at the main band's line (at beta) or the bottom.
double decoys(double x, double y, double beta, double psi, double rsign) {
  double v = y < 0.8 * 5 * kD ? 25.0 : 0.0;
  const double a = -(90 * kRad - psi);  // direction angle of the radial line from (0, kH)
  const double along = x * std::cos(a) + (y - kH) * std::sin(a);
  // where the radial line meets the main band's centreline y = x tan(beta)
  const double ux = std::cos(a), uy = std::sin(a), tb = std::tan(beta);
  const double l_meet = beta > 0 ? kH / (tb * ux - uy) : 1e9;
  if (along > 0 && along < l_meet && std::fabs(dist(x, y, 0, kH, a)) < 2.5 * kD) v += rsign * 12;
  return v;
}

struct Case {
  double beta_deg, t_d50;
};

// Straight bands of 30, 40 and 55 deg, 5 and 10 d50 thick (peak 15 deg), with grain-scale noise
// giving omega^c noise of sd 3 deg (as the real 5 mm runs), the bottom-layer decoy and a radial
// band of the opposite sign from the wall top: inclination within 2 deg, thickness within 15 %,
// found, significant, positive sign.
TEST(AnalysisShear, NoisyBandsWithDecoys) {
  const Case cases[] = {{30, 5}, {30, 10}, {40, 5}, {40, 10}, {55, 5}, {55, 10}};
  unsigned seed = 11;
  for (const Case& c : cases) {
    const double beta = c.beta_deg * kRad, t = c.t_d50 * kD;
    const Grid g = synthetic5(
        [&](double x, double y) {
          return band(dist(x, y, 0, 0, beta), t, 15) + decoys(x, y, beta, 40 * kRad, -1);
        },
        15.0, seed++);
    ShearZoneParams p;
    p.wall_top_y = 0.2;
    const ShearZones zs = find_shear_zones(g, p);
    const CurvedZone& z = zs.curved;
    SCOPED_TRACE("beta " + std::to_string(c.beta_deg) + " t/d50 " + std::to_string(c.t_d50));
    ASSERT_TRUE(z.found);
    EXPECT_EQ(z.sign, 1);
    EXPECT_GT(z.significance, 6);
    EXPECT_NEAR(z.fit_inclination_deg, c.beta_deg, 2);
    EXPECT_NEAR(z.chord_inclination_deg, c.beta_deg, 2);
    EXPECT_NEAR(z.ray_inclination_deg, c.beta_deg, 2);
    EXPECT_NEAR(z.thickness, t, 0.15 * t);
    EXPECT_TRUE(z.reaches_surface || c.beta_deg < 26);
    EXPECT_FALSE(z.ridge_x.empty());
    // the radial band ends at the main one: long enough (> 4 windows beyond the main band's
    // half-thickness) to pass the significance bar only where beta <= 40 deg and t = 5 d50
    if (c.beta_deg <= 40 && c.t_d50 <= 5) {
      ASSERT_TRUE(zs.radial.found) << zs.radial.significance << " " << zs.radial.score << " "
                                   << zs.radial.inclination_to_vertical_deg << " " << zs.radial.length;
      EXPECT_EQ(zs.radial.sign, -1);
      EXPECT_NEAR(zs.radial.inclination_to_vertical_deg, 40, 5);
    }
  }
}

// The radial band of the same sign as the main band (the harder case for the curved scan).
TEST(AnalysisShear, SameSignRadialBandDoesNotCaptureCurvedZone) {
  for (double bdeg : {30.0, 40.0, 55.0}) {
    const double beta = bdeg * kRad, t = 10 * kD;
    const Grid g = synthetic5(
        [&](double x, double y) {
          return band(dist(x, y, 0, 0, beta), t, 15) + decoys(x, y, beta, 35 * kRad, +1);
        },
        15.0, 5);
    const ShearZones zs = find_shear_zones(g, ShearZoneParams{});
    SCOPED_TRACE(bdeg);
    ASSERT_TRUE(zs.curved.found) << zs.curved.significance << " " << zs.curved.fit_inclination_deg
                                 << " " << zs.curved.score;
    EXPECT_NEAR(zs.curved.fit_inclination_deg, bdeg, 2);
    EXPECT_NEAR(zs.curved.thickness, t, 0.15 * t);
    if (zs.radial.found) {
      EXPECT_NEAR(zs.radial.inclination_to_vertical_deg, 35, 5);
    }
  }
}

// A curved band (circular arc from the wall foot, leaving it at 20 deg and steepening, kappa h =
// 0.5, about 50 deg where it meets the surface): the mean inclination (chord foot - surface) and the least-squares line within 2 deg of the
// band's own, thickness within 15 %.
TEST(AnalysisShear, CurvedBand) {
  const double theta0 = 20 * kRad, R = 2 * kH, t = 8 * kD;
  const double cx = -R * std::sin(theta0), cy = R * std::cos(theta0);
  const Grid g = synthetic5(
      [&](double x, double y) {
        return band(R - std::hypot(x - cx, y - cy), t, 15) + (y < 4 * kD ? 25.0 : 0.0);
      },
      15.0, 21);
  // the band's centreline where it meets the top valid window row, and its least-squares line
  const double ytop = g.y(g.ny - 1);
  const double xe = cx + std::sqrt(R * R - (ytop - cy) * (ytop - cy));
  const double chord = std::atan2(ytop, xe) / kRad;
  const CurvedZone z = find_curved_zone(g, ShearZoneParams{});
  ASSERT_TRUE(z.found);
  EXPECT_GT(z.curvature * kH, 0.2);
  EXPECT_NEAR(z.chord_inclination_deg, chord, 2);
  EXPECT_NEAR(z.start_inclination_deg, 20, 4);
  EXPECT_NEAR(z.thickness, t, 0.15 * t);
  // the path is the arc: every centreline point within 1 d50 of it
  for (std::size_t k = 0; k < z.x.size(); ++k)
    if (!z.clipped[k]) { EXPECT_LT(std::fabs(std::hypot(z.x[k] - cx, z.y[k] - cy) - R), kD); }
}

// Noise alone (several seeds), and noise with only the decoys: no curved zone.
TEST(AnalysisShear, NoBandIsNotFound) {
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const Grid g = synthetic5([](double, double) { return 0.0; }, 15.0, seed);
    const CurvedZone z = find_curved_zone(g, ShearZoneParams{});
    EXPECT_FALSE(z.found) << "seed " << seed << " significance " << z.significance;
    EXPECT_LT(z.significance, 4);
    const Grid d = synthetic5([](double x, double y) { return decoys(x, y, 0, 40 * kRad, -1); },
                              15.0, seed + 100);
    const ShearZones zs = find_shear_zones(d, ShearZoneParams{});
    EXPECT_FALSE(zs.curved.found) << "seed " << seed << " significance " << zs.curved.significance
                                  << " at " << zs.curved.fit_inclination_deg;
    EXPECT_TRUE(zs.radial.found);
  }
  const Grid c = synthetic5([](double, double) { return 1.0; }, 0.0, 1);
  EXPECT_FALSE(find_curved_zone(c, ShearZoneParams{}).found);
}

// Straight band on the 1 mm grid, plateau profile: exact thickness, all estimates agree.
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
  EXPECT_NEAR(z.thickness_fwhm, t, 0.1 * t);
  EXPECT_GT(z.thickness_samples, 50);
  EXPECT_GT(z.fraction_in_shear, 0.9);
}

// Wall on the right (body at x < wall_x): the mirrored band is found the same way (the signs
// mirror too: sign fixed to the mirrored one).
TEST(AnalysisShear, MirroredBody) {
  const double beta = 40 * kRad, t = 0.020;
  const Grid g = synthetic([&](double x, double y) {
    return std::fabs(dist(0.4 - x, y, 0, 0, beta)) < t / 2 ? -20.0 : 0.0;
  });
  ShearZoneParams p;
  p.wall_x = 0.4;
  p.side = -1;
  const CurvedZone z = find_curved_zone(g, p);
  ASSERT_TRUE(z.found);
  EXPECT_EQ(z.sign, -1);
  EXPECT_NEAR(z.chord_inclination_deg, 40, 2);
  EXPECT_NEAR(z.thickness, t, 0.1 * t);
  p.curved_sense = -1;  // the active sense requested: nothing
  EXPECT_FALSE(find_curved_zone(g, p).found);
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

// ---- Zones wherever they form: ridges of the omega^c field (core/analysis_zones.h) ----

// The zone of `zs` of sign sgn whose inclination is nearest `deg`; null if none.
const RidgeZone* zone_near(const RidgeZones& zs, int sgn, double deg) {
  const RidgeZone* best = nullptr;
  for (const RidgeZone& z : zs.zones)
    if (z.sign == sgn && (!best || std::fabs(z.inclination_deg - deg) < std::fabs(best->inclination_deg - deg)))
      best = &z;
  return best;
}

// The width at half height of the parabolic band (band()) of peak A whose part above 5 deg is t.
double band_fwhm(double t, double A) { return t / std::sqrt(1 - 5.0 / A) / std::sqrt(2.0); }

// A straight band that starts on the bottom 0.12 m from the wall and rises at 35 deg to the
// surface, 10 d50 thick above 5 deg (peak 15 deg), with noise of sd 3 deg (the real 5 mm runs'),
// five noise seeds: one zone; its inclination within 2 deg; it starts within 1.5 windows of the
// bottom and ends within 1.5 windows of the top (the ridge is not looked for within about 1.65
// smoothing lengths of the body's edge), each end within half a window of the band's line;
// thickness above 5 deg within 15% and at half height within 20% (noise narrows a single field's
// profile by up to 18% here); mean rotation within 2 deg of the peak.
TEST(RidgeZones, StraightBandAwayFromTheWallFoot) {
  const double beta = 35 * kRad, x0 = 0.12, t = 10 * kD, w = 5 * kD;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const Grid g = synthetic5([&](double x, double y) { return band(dist(x, y, x0, 0, beta), t, 15); },
                              15.0, seed);
    const RidgeZones zs = find_ridge_zones(g);
    SCOPED_TRACE("seed " + std::to_string(seed));
    ASSERT_EQ(zs.zones.size(), 1u);
    const RidgeZone& z = zs.zones[0];
    EXPECT_EQ(z.sign, 1);
    EXPECT_NEAR(z.inclination_deg, 35, 2);
    EXPECT_NEAR(z.chord_inclination_deg, 35, 2);
    EXPECT_LT(z.start_y, g.y(0) + 1.5 * w);
    EXPECT_GT(z.end_y, g.y(g.ny - 1) - 1.5 * w);
    EXPECT_LT(std::fabs(dist(z.start_x, z.start_y, x0, 0, beta)), 0.5 * w);
    EXPECT_LT(std::fabs(dist(z.end_x, z.end_y, x0, 0, beta)), 0.5 * w);
    EXPECT_NEAR(z.thickness, t, 0.15 * t);
    EXPECT_NEAR(z.thickness_fwhm, band_fwhm(t, 15), 0.2 * band_fwhm(t, 15));
    EXPECT_NEAR(z.mean_deg, 15, 2);
    EXPECT_GT(z.significance, 6);
    EXPECT_NEAR(z.length, (g.y(g.ny - 1) - g.y(0)) / std::sin(beta), 3 * w / std::sin(beta));
  }
}

// Two bands apart, 30 deg from the wall foot (8 d50) and 60 deg from 0.3 m along the bottom
// (6 d50), of the same sign and of opposite signs: two zones, each with its sign, inclination
// within 2 deg and thickness within 15%.
TEST(RidgeZones, TwoBands) {
  const double a = 30 * kRad, b = 60 * kRad, ta = 8 * kD, tb = 6 * kD;
  for (double sb : {+1.0, -1.0}) {
    const Grid g = synthetic5(
        [&](double x, double y) {
          return band(dist(x, y, 0.0, 0, a), ta, 15) + sb * band(dist(x, y, 0.3, 0, b), tb, 15);
        },
        15.0, 7);
    const RidgeZones zs = find_ridge_zones(g);
    SCOPED_TRACE("second band's sign " + std::to_string(sb));
    ASSERT_EQ(zs.zones.size(), 2u);
    const RidgeZone* za = zone_near(zs, 1, 30);
    const RidgeZone* zb = zone_near(zs, static_cast<int>(sb), 60);
    ASSERT_TRUE(za && zb && za != zb);
    EXPECT_NEAR(za->inclination_deg, 30, 2);
    EXPECT_NEAR(zb->inclination_deg, 60, 2);
    EXPECT_NEAR(za->thickness, ta, 0.15 * ta);
    EXPECT_NEAR(zb->thickness, tb, 0.15 * tb);
    EXPECT_LT(std::fabs(dist(zb->start_x, zb->start_y, 0.3, 0, b)), 0.5 * 5 * kD);
    EXPECT_LT(zb->start_y, g.y(0) + 1.5 * 5 * kD);
  }
}

// A curved band (a circular arc from 0.1 m along the bottom, leaving it at 20 deg and steepening
// to about 50 deg at the surface), 8 d50 thick: one zone whose points lie within 1 d50 of the arc,
// its chord within 2 deg of the arc's chord between the same heights, thickness within 15%, a
// least-squares inclination between the arc's end angles, and steeper at its end than at its
// start.
TEST(RidgeZones, CurvedBand) {
  const double theta0 = 20 * kRad, R = 2 * kH, t = 8 * kD, x0 = 0.1;
  const double cx = x0 - R * std::sin(theta0), cy = R * std::cos(theta0);
  const Grid g = synthetic5([&](double x, double y) { return band(R - std::hypot(x - cx, y - cy), t, 15); },
                            15.0, 21);
  const RidgeZones zs = find_ridge_zones(g);
  ASSERT_EQ(zs.zones.size(), 1u);
  const RidgeZone& z = zs.zones[0];
  // the arc's chord between the heights where the zone starts and ends, which lie within 1.5
  // windows of the bottom and top rows
  const double yb = z.start_y, yt = z.end_y;
  EXPECT_LT(yb, g.y(0) + 1.5 * 5 * kD);
  EXPECT_GT(yt, g.y(g.ny - 1) - 1.5 * 5 * kD);
  const double xb = cx + std::sqrt(R * R - (yb - cy) * (yb - cy));
  const double xt = cx + std::sqrt(R * R - (yt - cy) * (yt - cy));
  const double chord = std::atan2(yt - yb, xt - xb) / kRad;
  EXPECT_NEAR(z.chord_inclination_deg, chord, 2);
  EXPECT_GT(z.inclination_deg, 20);
  EXPECT_LT(z.inclination_deg, 55);
  EXPECT_NEAR(z.thickness, t, 0.15 * t);
  for (std::size_t k = 0; k < z.x.size(); ++k)
    EXPECT_LT(std::fabs(std::hypot(z.x[k] - cx, z.y[k] - cy) - R), kD) << k;
  // the local direction steepens along it: the first third flatter than the last
  const std::size_t n = z.x.size(), m = n / 3;
  const double first = std::atan2(z.y[m] - z.y[0], z.x[m] - z.x[0]) / kRad;
  const double last = std::atan2(z.y[n - 1] - z.y[n - 1 - m], z.x[n - 1] - z.x[n - 1 - m]) / kRad;
  EXPECT_GT(last - first, 10);
}

// Noise alone (sd 3 deg, 100 seeds: the highest significance of a polyline long and high enough
// is 4.3, below the bar of 5), a uniform field and a uniform field with noise: no zone.
// A band below the paper's 5 deg (peak 4 deg) is no zone either, although it is a ridge.
TEST(RidgeZones, NoiseAloneGivesNoZone) {
  RidgeZoneParams all;  // every candidate, whatever its significance
  all.min_significance = -1e9;
  double worst = 0;
  for (unsigned seed = 1; seed <= 100; ++seed) {
    const Grid g = synthetic5([](double, double) { return 0.0; }, 15.0, seed);
    const RidgeZones zs = find_ridge_zones(g);
    EXPECT_TRUE(zs.zones.empty()) << "seed " << seed << ": " << zs.zones.size() << " zones, first "
                                  << (zs.zones.empty() ? 0.0 : zs.zones[0].significance);
    EXPECT_NEAR(zs.noise, 3, 0.6) << seed;
    for (const RidgeZone& z : find_ridge_zones(g, all).zones) worst = std::max(worst, z.significance);
  }
  std::printf("highest significance of a candidate on noise alone, 100 fields: %.2f\n", worst);
  EXPECT_LT(worst, 5);
  EXPECT_GT(worst, 2);  // candidates there are: the bar is what keeps them out
  EXPECT_TRUE(find_ridge_zones(synthetic5([](double, double) { return 10.0; }, 0.0, 1)).zones.empty());
  EXPECT_TRUE(find_ridge_zones(synthetic5([](double, double) { return 10.0; }, 15.0, 3)).zones.empty());
  const Grid weak = synthetic5([&](double x, double y) { return band(dist(x, y, 0.1, 0, 40 * kRad), 10 * kD, 4.999); },
                               0.0, 1);
  EXPECT_TRUE(find_ridge_zones(weak).zones.empty());
}

// Windows without grains (the body's free surface, an empty corner) are never in a zone: a band
// whose upper part lies in empty windows (above y = 0.14 m) ends within two windows below them.
TEST(RidgeZones, EmptyWindowsEndAZone) {
  Grid g = synthetic5([&](double x, double y) { return band(dist(x, y, 0.1, 0, 40 * kRad), 10 * kD, 15); },
                      0.0, 1);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      if (g.y(j) > 0.14) { g.at(i, j) = 0; g.counts[static_cast<std::size_t>(j) * g.nx + i] = 0; }
  const RidgeZones zs = find_ridge_zones(g);
  ASSERT_EQ(zs.zones.size(), 1u);
  EXPECT_NEAR(zs.zones[0].inclination_deg, 40, 2);
  EXPECT_LT(zs.zones[0].end_y, 0.14);
  EXPECT_GT(zs.zones[0].end_y, 0.14 - 2 * 5 * kD);
}

}  // namespace
}  // namespace dem
