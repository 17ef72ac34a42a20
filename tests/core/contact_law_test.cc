// contact_law_test.cc: the contact law of the paper (eqs. 1-7) against closed-form answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

#include "core/contact_law.h"
#include "core/frame.h"
#include "tests/core/test_scenes.h"

namespace dem {
namespace {
using namespace dem::testing;

struct Impact {
  double duration;     // s
  double restitution;  // |v_out| / |v_in|
};

// One sphere (radius R) flying at v0 into the bottom wall, or two spheres head-on. Returns the
// measured contact duration and restitution coefficient.
Impact run_impact(bool two_spheres, bool planar, double alpha, double zeta = 0) {
  const double R = 0.01, v0 = 0.1;
  Model m = empty_model(1e7);
  m.numerics.damping = alpha;
  m.numerics.contact_damping = zeta;
  const uint8_t bl = planar ? kDofPlanar : 0;
  add_sphere(m, R, bl);
  if (two_spheres) add_sphere(m, R, bl);
  else m.walls.push_back(plane(0, 0, 0, 0, 1, 0));
  finalize_model(m);
  State s;
  init_state(m, s);
  s.y[0] = R + 1e-4;
  s.vy[0] = -v0;
  if (two_spheres) { s.y[1] = -R - 1e-4; s.vy[1] = v0; }
  const double kn = m.material.E_c * R;  // K_n = E_c 2RR/(2R) = E_c R, same for the wall
  const double meff = two_spheres ? m.mass[0] / 2 : m.mass[0];
  const double t_c = kPi * std::sqrt(meff / kn);
  s.dt = t_c / 2000;
  int64_t in_contact = 0;
  bool touched = false;
  for (int k = 0; k < 20000; ++k) {
    step(m, s);
    const bool c = two_spheres ? s.contacts > 0 : (s.wall_pairs.size() && s.wall_pairs.fn[0] > 0);
    if (c) { ++in_contact; touched = true; }
    if (touched && !c) break;
  }
  return {in_contact * s.dt, std::abs(s.vy[0]) / v0};
}

TEST(NormalImpact, SphereOnWallDurationAndRestitution) {
  // contact duration pi sqrt(m/K_n) within 1%; restitution 1 without damping
  for (bool planar : {false, true}) {
    Model m = empty_model(1e7);
    add_sphere(m, 0.01);
    const double t_c = kPi * std::sqrt(m.mass[0] / (1e7 * 0.01));
    Impact r = run_impact(false, planar, 0.0);
    EXPECT_NEAR(r.duration / t_c, 1.0, 0.01) << "planar=" << planar;
    EXPECT_NEAR(r.restitution, 1.0, 1e-3);
  }
}

TEST(NormalImpact, SphereOnSphereDurationAndRestitution) {
  Model m = empty_model(1e7);
  add_sphere(m, 0.01);
  const double t_c = kPi * std::sqrt(m.mass[0] / 2 / (1e7 * 0.01));
  for (bool planar : {false, true}) {
    Impact r = run_impact(true, planar, 0.0);
    EXPECT_NEAR(r.duration / t_c, 1.0, 0.01);
    EXPECT_NEAR(r.restitution, 1.0, 1e-3);
  }
}

TEST(NormalImpact, LocalDampingRestitution) {
  // Cundall damping (eq. 7) scales the force by (1+alpha) while loading and (1-alpha) while
  // unloading: e = sqrt((1-alpha)/(1+alpha)). Tolerance 1%.
  for (double alpha : {0.08, 0.3}) {
    const double e = std::sqrt((1 - alpha) / (1 + alpha));
    EXPECT_NEAR(run_impact(false, false, alpha).restitution / e, 1.0, 0.01) << alpha;
    EXPECT_NEAR(run_impact(true, true, alpha).restitution / e, 1.0, 0.01) << alpha;
  }
}

TEST(NormalImpact, ContactDashpotRestitution) {
  // The linear spring-dashpot whose force is clamped at zero (no pull): the contact ends when
  // the force vanishes, with e = exp(-(zeta/w)(pi - atan(2 zeta w / (w^2 - zeta^2)))),
  // w = sqrt(1 - zeta^2), for zeta < 1/sqrt(2) (Schwager & Poeschel 2007, Phys. Rev. E 75,
  // 051304, eq. 15 in units of the undamped frequency). Tolerance 1%; in the layer's planar
  // law, a sphere on the wall and two spheres head-on (the reduced mass m/2).
  for (double zeta : {0.05, 0.2, 0.5}) {
    const double w = std::sqrt(1 - zeta * zeta);
    const double e = std::exp(-(zeta / w) * (kPi - std::atan(2 * zeta * w / (w * w - zeta * zeta))));
    EXPECT_NEAR(run_impact(false, true, 0.0, zeta).restitution / e, 1.0, 0.01) << zeta;
    EXPECT_NEAR(run_impact(true, true, 0.0, zeta).restitution / e, 1.0, 0.01) << zeta;
  }
}

TEST(NormalImpact, ContactDashpotHoldsTheTimeStepBelowItsStabilityLimit) {
  // the leapfrog with a dashpot is stable for omega dt < 2 (sqrt(1 + z^2) - z); the cap keeps
  // dt_safety at 0.9 of sqrt(2) (sqrt(1 + 2 zeta^2) - sqrt(2) zeta) (core/simulation.cc)
  for (double zeta : {0.3, 0.9}) {
    const double cap = dashpot_safety_cap(zeta);
    const double z = std::sqrt(2.0) * zeta, limit = 2 * (std::sqrt(1 + z * z) - z);
    EXPECT_NEAR(std::sqrt(2.0) * cap, 0.9 * limit, 1e-12) << zeta;
    Model m = empty_model(1e7);
    m.numerics.dt_safety = 1.0;
    m.numerics.contact_damping = zeta;
    add_sphere(m, 0.01, kDofPlanar);
    add_sphere(m, 0.01, kDofPlanar);
    ASSERT_EQ(finalize_model(m), "");
    State s;
    init_state(m, s);
    s.x[1] = 0.0199;  // pressed together
    choose_time_step(m, s);
    EXPECT_NEAR(s.dt, std::min(1.0, cap) * stable_dt(m, s), 1e-15) << zeta;
  }
  EXPECT_GT(dashpot_safety_cap(0.3), 0.8);  // the accurate preset's dt_safety stands
}

TEST(NormalImpact, ContactDashpotNeedsThePlanarStep) {
  Model m = empty_model(1e7);
  m.numerics.contact_damping = 0.2;
  add_sphere(m, 0.01);  // free in 3D
  EXPECT_NE(finalize_model(m).find("contact_damping"), std::string::npos);
  m.numerics.contact_damping = 1.0;
  m.blocked[0] = kDofPlanar;
  EXPECT_NE(finalize_model(m).find("[0, 1)"), std::string::npos);
}

TEST(ContactLaw, SignsOfNormalAndTangentialForce) {
  LawParams p{1e7, 0.3, std::tan(0.5), 0.7, 0.4, false, false};
  double ft = 0, mz = 0, fx, fy, ta, tb;
  // loading tangentially builds a spring
  planar_contact<true>(p, p.tan_mu, 1, 0, 1e-4, 0.01, 0.01, 0, 1e-3, 0, 0, 1e-3, ft, mz, fx, fy, ta, tb);
  EXPECT_LT(ft, 0);  // opposes b's relative motion along +t
  EXPECT_GT(fx, 0);  // normal force pushes b away from a along +n
  EXPECT_DOUBLE_EQ(fx, 1e7 * 0.01 * 1e-4);
}

// The one 3D law of moment form L, taken through its two branch policies (the per-pair loops and
// the wall contacts use Branches, the vectorised pass Selects), on random contacts that stick or
// slide, roll or reach the rolling cap, twist, start from zero history or carry one.
template <RollingLaw L>
void branches_and_selects_agree() {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  auto unit = [&] {
    Vec3 v{u(rng), u(rng), u(rng)};
    const double l = std::sqrt(dot(v, v));
    return v * (1 / l);
  };
  auto same = [](const Vec3& a, const Vec3& b) {
    return std::memcmp(&a.x, &b.x, sizeof(double)) == 0 && std::memcmp(&a.y, &b.y, sizeof(double)) == 0 &&
           std::memcmp(&a.z, &b.z, sizeof(double)) == 0;
  };
  for (bool min_radius : {false, true}) {
    LawParams p{1e7, 0.3, std::tan(0.5), 0.7, 0.4, min_radius, true};
    int sliding = 0, rolling_capped = 0, fresh = 0;
    for (int k = 0; k < 2000; ++k) {
      const double ra = 0.001 * (1 + 0.5 * u(rng)), rb = 0.001 * (1 + 0.5 * u(rng));
      const double U = 1e-5 * (1.01 + u(rng)), dt = 1e-5;
      const Vec3 n = unit();
      const double vs = k % 3 == 0 ? 10.0 : 0.01;  // fast contacts slide and reach the cap
      const Vec3 dv = Vec3{u(rng), u(rng), u(rng)} * vs;
      const Vec3 wa = Vec3{u(rng), u(rng), u(rng)} * (vs / ra), wb = Vec3{u(rng), u(rng), u(rng)} * (vs / rb);
      SpatialHistory h0{{0, 0, 0}, {0, 0, 0}, 0, {0, 0, 0}};
      if (k % 4 != 0) {  // a contact with history: its previous normal near n
        h0.np = unit() * 0.01 + n;
        h0.np = h0.np * (1 / std::sqrt(dot(h0.np, h0.np)));
        h0.fs = Vec3{u(rng), u(rng), u(rng)} * 0.01;
        h0.mb = Vec3{u(rng), u(rng), u(rng)} * 1e-6;
        h0.mtw = 1e-6 * u(rng);
      } else {
        ++fresh;
      }
      const double kn = normal_stiffness(p.E_c, ra, rb);
      SpatialHistory hb = h0, hs = h0;
      SpatialForces ob, os;
      const double fb = spatial_contact<true, true, Branches, L>(p, p.tan_mu, kn, n, U, ra, rb, dv, wa, wb, dt, hb, ob);
      const double fs = spatial_contact<true, true, Selects, L>(p, p.tan_mu, kn, n, U, ra, rb, dv, wa, wb, dt, hs, os);
      ASSERT_EQ(std::memcmp(&fb, &fs, sizeof(double)), 0) << k;
      ASSERT_TRUE(same(hb.fs, hs.fs) && same(hb.mb, hs.mb) && same(hb.np, hs.np)) << k;
      ASSERT_EQ(std::memcmp(&hb.mtw, &hs.mtw, sizeof(double)), 0) << k;
      ASSERT_TRUE(same(ob.f, os.f) && same(ob.ta, os.ta) && same(ob.tb, os.tb)) << k;
      const double cap = fb * p.tan_mu, mcap = p.eta * rolling_radius(p, ra, rb) * fb;
      if (dot(hb.fs, hb.fs) >= 0.999999 * cap * cap) ++sliding;
      if (dot(hb.mb, hb.mb) >= 0.999999 * mcap * mcap) ++rolling_capped;
    }
    EXPECT_GT(sliding, 100);
    EXPECT_GT(rolling_capped, 100);
    EXPECT_GT(fresh, 100);
  }
}

TEST(ContactLaw, SpatialKernelBranchesAndSelectsAgreeToTheBit) {
  branches_and_selects_agree<RollingLaw::kIncremental>();
  branches_and_selects_agree<RollingLaw::kElastic>();
  branches_and_selects_agree<RollingLaw::kTotal>();
}

TEST(Coulomb, TangentialPushSaturatesAtFnTanMu) {
  // a sphere held in place (translation and rotation blocked) pressed into the bottom wall by an
  // overlap U0; the wall slides along x: F_s grows as K_s v t, then caps at F_n tan(mu).
  for (bool planar : {false, true}) {
    const double R = 0.01, U0 = 1e-5, v = 1e-3, mu = 25;
    Model m = empty_model(1e7, mu);
    add_sphere(m, R, kDofAll);
    m.walls.push_back(plane(0, 0, 0, 0, 1, 0, mu));
    finalize_model(m);
    ASSERT_EQ(m.planar, true);  // fully blocked grains pass the planar test
    if (!planar) set_force_general_kernel(true);
    State s;
    init_state(m, s);
    s.y[0] = R - U0;
    s.wall_vx[0] = v;
    s.dt = 1e-5;
    const double kn = 1e7 * R, ks = 0.3 * kn, fn = kn * U0, cap = fn * std::tan(mu * kPi / 180);
    for (int k = 1; k <= 3000; ++k) {
      step(m, s);
      const double ft = std::abs(s.fx[0]);
      const double expect = std::min(ks * v * k * s.dt, cap);
      ASSERT_NEAR(ft, expect, 1e-9 * cap) << "step " << k;
    }
    set_force_general_kernel(false);
  }
}

// A sphere on an incline (gravity tilted by theta from the wall normal). Returns the distance
// travelled along the slope and the final angular velocity after time T.
struct SlopeRun { double along, wz, accel; };
SlopeRun run_slope(double theta_deg, double mu_deg, bool block_rotation, bool rolling, double eta,
                   bool planar) {
  const double R = 0.005, g = 9.81, th = theta_deg * kPi / 180;
  Model m = empty_model(1e7, mu_deg, rolling);
  m.material.eta = eta;
  uint8_t bl = planar ? kDofPlanar : 0;
  if (block_rotation) bl |= kDofRX | kDofRY | kDofRZ;
  add_sphere(m, R, bl);
  Wall w = plane(0, 0, 0, 0, 1, 0, mu_deg);
  m.walls.push_back(w);
  m.gravity[0] = g * std::sin(th);
  m.gravity[1] = -g * std::cos(th);
  m.numerics.damping = 0;
  finalize_model(m);
  State s;
  init_state(m, s);
  const double kn = 1e7 * R;
  s.y[0] = R - m.mass[0] * g * std::cos(th) / kn;  // start at the static overlap
  s.dt = 0.05 * std::sqrt(m.mass[0] / kn);
  // let the contact settle with heavy damping first (tilted gravity on)
  const int n1 = static_cast<int>(0.05 / s.dt), n2 = static_cast<int>(0.2 / s.dt);
  for (int k = 0; k < n1; ++k) step(m, s);
  const double x1 = s.x[0], v1 = s.vx[0], t1 = s.time;
  for (int k = 0; k < n2; ++k) step(m, s);
  const double T = s.time - t1;
  return {s.x[0] - x1, s.wz[0], 2 * (s.x[0] - x1 - v1 * T) / (T * T)};
}

TEST(Coulomb, NonRotatingSphereOnSlope) {
  // holds below the friction angle; slides above it with a = g (sin t - cos t tan mu), within 1%
  const double mu = 20, g = 9.81;
  for (bool planar : {true, false}) {
    if (!planar) set_force_general_kernel(true);
    SlopeRun hold = run_slope(18, mu, true, false, 0, planar);
    EXPECT_LT(std::abs(hold.along), 1e-5) << "creeps below the friction angle";
    for (double th : {25.0, 40.0}) {
      SlopeRun slide = run_slope(th, mu, true, false, 0, planar);
      const double t = th * kPi / 180;
      const double a = g * (std::sin(t) - std::cos(t) * std::tan(mu * kPi / 180));
      EXPECT_NEAR(slide.accel / a, 1.0, 0.01) << "theta " << th;
    }
    set_force_general_kernel(false);
  }
}

TEST(Rolling, MomentGrowsAsKrThetaAndSaturates) {
  // sphere pressed into the wall with fixed overlap, spinning at a prescribed rate w0 about z:
  // M = -K_r w0 t until |M| = eta R F_n (wall: mean radius = R).
  for (bool general : {false, true}) {
    const double R = 0.01, U0 = 1e-5, w0 = 0.1;
    Model m = empty_model(1e7, 89, true);
    add_sphere(m, R, kDofAll);
    m.walls.push_back(plane(0, 0, 0, 0, 1, 0, 89));
    finalize_model(m);
    set_force_general_kernel(general);
    State s;
    init_state(m, s);
    s.y[0] = R - U0;
    s.wz[0] = w0;
    s.dt = 1e-5;
    const double kn = 1e7 * R, ks = 0.3 * kn, kr = 0.7 * ks * R * R, cap = 0.4 * R * kn * U0;
    bool saturated = false;
    for (int k = 1; k <= 20000; ++k) {
      step(m, s);
      const double mz = s.wall_pairs.m_z[0];
      const double expect = std::min(kr * w0 * k * s.dt, cap);
      ASSERT_NEAR(std::abs(mz), expect, 1e-9 * cap) << "step " << k;
      // stored moment acts on the wall (b), whose rotation relative to the grain is -w0: it is
      // positive, and the grain gets -mz, opposing its spin
      EXPECT_GE(mz, 0);
      EXPECT_LE(s.tz[0], 0);
      if (expect == cap) saturated = true;
    }
    EXPECT_TRUE(saturated);
    set_force_general_kernel(false);
  }
}

// Two grains of radius R stacked along y with a fixed overlap, turned against each other without
// slip (a at -w/2, b at +w/2 about z: the relative velocity at the contact is zero, so the
// tangential force stays zero and the torque on b is the contact moment alone): the relative
// rotation theta = int (wb - wa) dt goes from 0 to 3 theta_c (theta_c = M_max / K_r, the
// rotation at the cap of eq. 6), back to 0 and on to -1.5 theta_c. The moment on b, M (the
// torque s.tz[b]; a gets -M), against the closed form of each law (core/contact_law.h):
//   elastic      M = -K_r theta: it grows without bound (3 M_max at the turn);
//   total        M = clamp(-K_r theta, M_max): back to zero where theta is;
//   incremental  dM = -K_r dtheta, clamped at each step: -M_max at the turn, then it unloads
//                elastically by 2 M_max to +M_max and stays there: +M_max with theta back at 0.
// Through every loop of the step: the layer's and the general kernel, vectorised and per pair.
// Tolerance 1e-9 M_max (the rounding of the 17,000 summed increments is about 1e-12 of it).
TEST(Rolling, MomentLawVariantsUnderAnImposedRelativeRotation) {
  const double R = 0.01, U0 = 1e-5, w = 0.1, dt = 1e-5, E = 1e7;
  const double kn = E * R, kr = 0.7 * 0.3 * kn * R * R, mcap = 0.4 * R * kn * U0;
  const double theta_c = mcap / kr;
  const int n_turn = static_cast<int>(std::ceil(3 * theta_c / (w * dt)));
  const int n_back = n_turn, n_on = n_turn / 2;
  for (RollingLaw law : {RollingLaw::kIncremental, RollingLaw::kElastic, RollingLaw::kTotal}) {
    for (bool general : {false, true}) {
      for (bool scalar : {false, true}) {
        Model m = empty_model(E, 30, true);
        m.numerics.rolling_law = law;
        add_sphere(m, R, kDofAll);
        add_sphere(m, R, kDofAll & ~kDofX);  // not fixed, so the pair is in the list
        ASSERT_EQ(finalize_model(m), "");
        set_force_general_kernel(general);
        set_scalar_loops(scalar);
        const std::string what = step_variant(m) + (scalar ? " per pair" : "") +
                                 " law " + std::to_string(static_cast<int>(law));
        State s;
        init_state(m, s);
        s.y[1] = 2 * R - U0;
        s.dt = dt;
        double theta = 0, m_inc = 0, worst = 0, m_turn = 0, m_back = 0, m_end = 0;
        for (int k = 1; k <= n_turn + n_back + n_on; ++k) {
          const double sign = k <= n_turn ? 1.0 : -1.0;
          s.wz[0] = -0.5 * sign * w;
          s.wz[1] = 0.5 * sign * w;
          step(m, s);
          theta += sign * w * dt;
          m_inc = std::min(std::max(m_inc - kr * sign * w * dt, -mcap), mcap);
          const double expect = law == RollingLaw::kElastic ? -kr * theta
                              : law == RollingLaw::kTotal   ? std::min(std::max(-kr * theta, -mcap), mcap)
                                                            : m_inc;
          ASSERT_EQ(s.contacts, 1) << what;
          worst = std::max(worst, std::abs(s.tz[1] - expect));
          EXPECT_EQ(s.tz[0], -s.tz[1]) << what << " step " << k;
          if (k == n_turn) m_turn = s.tz[1];
          if (k == n_turn + n_back) m_back = s.tz[1];
          if (k == n_turn + n_back + n_on) m_end = s.tz[1];
        }
        set_force_general_kernel(false);
        set_scalar_loops(false);
        EXPECT_LT(worst, 1e-9 * mcap) << what;
        EXPECT_EQ(s.x[1], 0.0) << what << ": no tangential force, b does not move";
        if (law == RollingLaw::kElastic) {
          EXPECT_NEAR(m_turn / mcap, -3, 0.01) << what;
          EXPECT_NEAR(m_back / mcap, 0, 1e-9) << what;
          EXPECT_NEAR(m_end / mcap, 1.5, 0.01) << what;
        } else if (law == RollingLaw::kTotal) {
          EXPECT_NEAR(m_turn / mcap, -1, 1e-9) << what;
          EXPECT_NEAR(m_back / mcap, 0, 1e-9) << what;
          EXPECT_NEAR(m_end / mcap, 1, 1e-9) << what;
        } else {
          EXPECT_NEAR(m_turn / mcap, -1, 1e-9) << what;
          EXPECT_NEAR(m_back / mcap, 1, 1e-9) << what;
          EXPECT_NEAR(m_end / mcap, 1, 1e-9) << what;
        }
      }
    }
  }
}

// The moment law of a grain-wall contact is the variant's too (the wall acts as a grain of the
// same radius, wb = 0): a grain spun on a frictionless wall with a fixed overlap, one way to
// 2 theta_c and back to 0; frictionless, so the torque on the grain is the moment alone: zero
// again with the elastic and the total law, the reversed cap with the incremental one.
TEST(Rolling, WallContactsFollowTheMomentLaw) {
  const double R = 0.01, U0 = 1e-5, w = 0.1, dt = 1e-5, E = 1e7;
  const double kn = E * R, kr = 0.7 * 0.3 * kn * R * R, mcap = 0.4 * R * kn * U0;
  const int n = static_cast<int>(std::ceil(2 * (mcap / kr) / (w * dt)));
  for (RollingLaw law : {RollingLaw::kIncremental, RollingLaw::kElastic, RollingLaw::kTotal}) {
    for (bool general : {false, true}) {
      Model m = empty_model(E, 0, true);
      m.numerics.rolling_law = law;
      add_sphere(m, R, kDofAll);
      m.walls.push_back(plane(0, 0, 0, 0, 1, 0, 0));
      ASSERT_EQ(finalize_model(m), "");
      set_force_general_kernel(general);
      State s;
      init_state(m, s);
      s.y[0] = R - U0;
      s.dt = dt;
      for (int k = 0; k < 2 * n; ++k) {
        s.wz[0] = k < n ? w : -w;
        step(m, s);
      }
      set_force_general_kernel(false);
      // the grain's relative rotation against the wall is back to 0 (within one step's turn)
      const double m_end = s.tz[0];
      const double turn = kr * w * dt;
      if (law == RollingLaw::kIncremental) EXPECT_NEAR(m_end, mcap, turn) << general;  // the cap, reversed
      else EXPECT_NEAR(m_end, 0, turn) << general;
    }
  }
}

TEST(Rolling, SphereOnSlopeHoldsBelowCapAngle) {
  // with friction high enough not to slide, the moment cap eta R F_n holds the sphere while
  // m g sin(t) (R - U/2) < eta R m g cos(t), i.e. tan(t) < eta (to O(U/R)); above it rolls.
  const double eta = 0.3, mu = 60;
  const double crit = std::atan(eta) * 180 / kPi;  // 16.7 deg
  for (bool planar : {true, false}) {
    if (!planar) set_force_general_kernel(true);
    SlopeRun hold = run_slope(crit - 1.5, mu, false, true, eta, planar);
    EXPECT_LT(std::abs(hold.along), 1e-5) << "rolls below the cap angle";
    SlopeRun roll = run_slope(crit + 1.5, mu, false, true, eta, planar);
    EXPECT_GT(roll.along, 1e-3) << "does not roll above the cap angle";
    EXPECT_LT(roll.wz, 0) << "rolls down the +x slope clockwise (negative z spin)";
    set_force_general_kernel(false);
  }
}

TEST(Rolling, PaperRotationSignIsPositiveClockwise) {
  // a sphere rolling down an incline towards +x on a floor below it turns clockwise (seen with
  // x right, y up): the paper counts that rotation as positive
  SlopeRun r = run_slope(5, 60, false, false, 0, true);
  ASSERT_GT(r.along, 0);
  EXPECT_LT(r.wz, 0);
  EXPECT_GT(paper_rotation_deg(r.wz), 0);
  EXPECT_DOUBLE_EQ(paper_rotation_deg(-kPi / 2), 90.0);
}

TEST(Rolling, WithoutMomentsASphereRollsOnAnyIncline) {
  SlopeRun r = run_slope(5, 60, false, false, 0, true);
  // pure rolling of a solid sphere: a = 5/7 g sin(t)
  const double a = 5.0 / 7.0 * 9.81 * std::sin(5 * kPi / 180);
  EXPECT_NEAR(r.accel / a, 1.0, 0.02);
}

}  // namespace
}  // namespace dem
