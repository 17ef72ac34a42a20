// element_test_test.cc: the element tests' shared parts (api/element_test.h): the servo law,
// the strength, dilatancy and earth-pressure formulas against their closed forms, the hold
// monitor, the summary on a made series, and the wall cell's stress on an elastic lattice
// against the stiffness of its chains of springs.
#include "api/element_test.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/simulation.h"

namespace {

using api::WallCell;
constexpr double kPi = 3.14159265358979323846;

TEST(ElementTest, ServoClosesTheFractionAlphaOfTheForceErrorInOneStep) {
  // v dt K_w = alpha (target - sigma) A: the force the wall's contacts take in one step
  const double A = 1e-3, kw = 2e6, dt = 1e-6, alpha = 0.3;
  const double v = api::servo_speed(9e4, 1e5, A, kw, dt, alpha, 1e9);
  EXPECT_NEAR(v * dt * kw, alpha * (1e5 - 9e4) * A, 1e-12);
  EXPECT_GT(v, 0);  // too little stress: into the sample
  EXPECT_LT(api::servo_speed(1.1e5, 1e5, A, kw, dt, alpha, 1e9), 0);
  // capped both ways; a wall without contact closes in at the cap
  EXPECT_EQ(api::servo_speed(0, 1e5, A, kw, dt, alpha, 0.01), 0.01);
  EXPECT_EQ(api::servo_speed(1e9, 1e5, A, kw, dt, alpha, 0.01), -0.01);
  EXPECT_EQ(api::servo_speed(0, 1e5, A, 0, dt, alpha, 0.02), 0.02);
}

TEST(ElementTest, IntegralPartRemovesTheLagOfAMovingWallWithoutWindUp) {
  // a constant proportional speed v_p: after k steps the bias is k v_p / n, the speed
  // (k + 1) v_p / n + ... = v_p + k v_p / n
  double bias = 0;
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(api::servo_pi_speed(1e-3, bias, 1.0, 100), 1e-3 * (1 + k / 100.0), 1e-15);
  EXPECT_NEAR(bias, 10 * 1e-5, 1e-15);
  // at the cap the bias stands still (no wind-up)
  const double b0 = bias;
  EXPECT_EQ(api::servo_pi_speed(5.0, bias, 1.0, 100), 1.0);
  EXPECT_EQ(api::servo_pi_speed(-5.0, bias, 1.0, 100), -1.0);
  EXPECT_EQ(bias, b0);
  // n = 0: proportional only
  EXPECT_EQ(api::servo_pi_speed(0.25, bias, 1.0, 0), 0.25);
  EXPECT_EQ(bias, b0);
}

TEST(ElementTest, FrictionAndDilatancyAnglesOfTheirClosedForms) {
  // sigma_1 = 3 sigma_3: sin phi = 1/2, phi = 30 deg; equal stresses: 0
  EXPECT_NEAR(api::friction_angle_deg(3e5, 1e5), 30.0, 1e-12);
  EXPECT_NEAR(api::friction_angle_deg(1e5, 1e5), 0.0, 1e-12);
  EXPECT_EQ(api::friction_angle_deg(0, 0), 0.0);
  // no volume change: psi = 0; d eps_v / d eps_1 = -1 (dilating): sin psi = 1/3
  EXPECT_NEAR(api::dilatancy_angle_deg(0), 0.0, 1e-12);
  EXPECT_NEAR(api::dilatancy_angle_deg(-1), std::asin(1.0 / 3) * 180 / kPi, 1e-12);
  EXPECT_LT(api::dilatancy_angle_deg(0.5), 0);  // contracting
  // Rankine K_p(30 deg) = 3; Coulomb's without wall friction is Rankine's; wall friction raises it
  EXPECT_NEAR(api::kp_rankine(30), 3.0, 1e-12);
  EXPECT_NEAR(api::kp_coulomb(30, 0), 3.0, 1e-12);
  EXPECT_GT(api::kp_coulomb(30, 15), 3.0);
  // Coulomb K_p(30, 20) = 6.105 (the formula in element_test.h, evaluated by hand)
  const double phi = 30 * kPi / 180, d = 20 * kPi / 180;
  const double b = 1 - std::sqrt(std::sin(phi + d) * std::sin(phi) / std::cos(d));
  EXPECT_NEAR(api::kp_coulomb(30, 20), std::cos(phi) * std::cos(phi) / (std::cos(d) * b * b), 1e-12);
  EXPECT_NEAR(api::kp_coulomb(30, 20), 6.105, 0.01);
}

TEST(ElementTest, HoldMonitorFailsOnlyAfterTheSpan) {
  api::HoldMonitor h(0.1, 0.01);
  EXPECT_EQ(h.observe(0.000, 0.05, "left"), "");
  EXPECT_EQ(h.observe(0.001, 0.20, "left"), "");  // out from 0.001
  EXPECT_EQ(h.observe(0.010, 0.20, "left"), "");
  EXPECT_EQ(h.observe(0.012, 0.05, "left"), "");  // back within: the span starts again
  EXPECT_EQ(h.observe(0.013, 0.20, "left"), "");
  EXPECT_EQ(h.observe(0.020, std::nan(""), "left"), "");  // NaN counts as out
  const std::string e = h.observe(0.0235, 0.20, "right");
  EXPECT_NE(e.find("right wall cannot hold"), std::string::npos) << e;
}

TEST(ElementTest, SummaryOfAMadeSeries) {
  // phi rises to 40 deg at eps 0.05, then falls to 30 deg; eps_v = 0.01 - 0.5 (eps - 0.05) near
  // the peak (dilating at d eps_v / d eps_1 = -0.5)
  std::vector<double> e1, ev, s1, s3;
  for (int k = 0; k <= 200; ++k) {
    const double e = 0.001 * k;
    const double phi = e <= 0.05 ? 40 * e / 0.05 : e <= 0.1 ? 40 - 10 * (e - 0.05) / 0.05 : 30;
    const double sp = std::sin(phi * kPi / 180);
    e1.push_back(e);
    ev.push_back(0.01 - 0.5 * (e - 0.05));
    s3.push_back(1e5);
    s1.push_back(1e5 * (1 + sp) / (1 - sp));
  }
  const auto b = api::element_summary(e1, ev, s1, s3, 0.01, 18, 0.6, 0.7);
  EXPECT_NEAR(b["phi_peak_deg"].get<double>(), 40, 1e-9);
  EXPECT_NEAR(b["axial_strain_at_peak"].get<double>(), 0.05, 1e-12);
  EXPECT_NEAR(b["phi_residual_deg"].get<double>(), 30, 1e-9);  // the last quarter: eps >= 0.15
  EXPECT_NEAR(b["dilatancy_rate_at_peak"].get<double>(), -0.5, 1e-9);
  EXPECT_NEAR(b["dilatancy_deg_at_peak"].get<double>(), std::asin(0.5 / 2.5) * 180 / kPi, 1e-9);
  EXPECT_NEAR(b["K_p_rankine"]["phi_peak"].get<double>(), api::kp_rankine(40), 1e-12);
  EXPECT_EQ(b["e0"], 0.6);
  EXPECT_EQ(b["e_end"], 0.7);
}

// A simple-cubic lattice of n^3 equal spheres (radius R, touching) between six frictionless
// walls that touch it, compressed along y by the top wall. Each column is a chain of n + 1
// springs in series, all K_n = E_c R (grain-grain E_c 2RR/(R+R); a wall acts as a grain of the
// same radius), so a shortening delta = eps n 2R gives F = E_c R delta / (n + 1) on a column
// of area (2R)^2: sigma_1 = E_c eps n / (2 (n + 1)); the lattice has no lateral coupling
// (frictionless, columns aligned), so the lateral walls, a gap g away, carry nothing (the face
// area is then (L + 2g)^2 for the n^2 columns).
TEST(ElementTest, LatticeStressOfTheWallCellIsTheChainsStiffness) {
  const int n = 4;
  const double R = 0.0025, L = 2 * R * n, g = 1e-6;
  dem::Model m;
  m.material.friction_deg = 0;
  m.numerics.rolling = false;
  m.numerics.damping = 0.5;
  m.gravity[1] = 0;
  for (int k = 0; k < n * n * n; ++k) dem::add_sphere(m, R);
  for (int w = 0; w < 6; ++w) {
    dem::Wall wl;
    const int a = w / 2;
    wl.normal[0] = wl.normal[1] = wl.normal[2] = 0;
    wl.point[a] = (w % 2 ? L : 0) + (a == 1 ? 0 : w % 2 ? g : -g);
    wl.normal[a] = w % 2 ? -1 : 1;
    wl.friction_deg = 0;
    m.walls.push_back(wl);
  }
  for (int a = 0; a < 3; ++a) m.domain_lo[a] = -L, m.domain_hi[a] = 2 * L;
  ASSERT_EQ(dem::finalize_model(m), "");
  dem::State s;
  dem::init_state(m, s);
  for (int i = 0, k = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int l = 0; l < n; ++l, ++k) {
        s.x[k] = R + 2 * R * i; s.y[k] = R + 2 * R * j; s.z[k] = R + 2 * R * l;
      }
  dem::choose_time_step(m, s);
  WallCell cell{&m, 3, 0};
  EXPECT_NEAR(cell.volume(s), L * (L + 2 * g) * (L + 2 * g), 1e-15);
  const double eps = 2e-4, v = 2e-3;  // the wall at 2 mm/s: far below the wave speed
  const int64_t move = static_cast<int64_t>(std::round(eps * L / (v * s.dt)));
  s.wall_vy[3] = -v;
  dem::steps(m, s, move);
  s.wall_vy[3] = 0;
  dem::steps(m, s, 20000);  // come to rest (damping 0.5)
  const double strain = (L - cell.len(s, 1)) / L;
  EXPECT_NEAR(strain, eps, 0.02 * eps);
  // the columns' force on the current area of the top face (the lateral walls stand)
  const double expect = n * n * m.material.E_c * R * strain * L / (n + 1) / ((L + 2 * g) * (L + 2 * g));
  EXPECT_NEAR(expect, m.material.E_c * strain * n / (2.0 * (n + 1)), 1e-3 * expect);
  EXPECT_NEAR(cell.sigma(s, 3), expect, 0.01 * expect);
  EXPECT_NEAR(cell.sigma(s, 2), expect, 0.01 * expect);  // the bottom carries the same
  EXPECT_NEAR(cell.sigma_axis(s, 0), 0.0, 1e-6 * expect);
  EXPECT_NEAR(cell.sigma_axis(s, 2), 0.0, 1e-6 * expect);
  // the stiffness each servo would use: n^2 touching columns on each axial wall, K_n = E_c R
  std::vector<double> k;
  cell.stiffness(s, k);
  EXPECT_NEAR(k[3], n * n * m.material.E_c * R, 1e-6 * k[3]);
  EXPECT_EQ(k[0], 0.0);
}

}  // namespace
