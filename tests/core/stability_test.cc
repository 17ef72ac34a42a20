// stability_test.cc: the stability guard (core/stability.h), check by check, and a quick subset
// of the stress suite (bench/stability, docs/stability.md): every breaking case is caught by the
// guard with a message that says what, when and what to change; no case ends with NaN.
#include "core/stability.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "core/simulation.h"
#include "tests/core/test_scenes.h"

namespace dem {
namespace {
using namespace dem::testing;

const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Every guard message: what ("unstable at step N: ..."), and what to change.
void expect_clear(const std::string& err, const std::string& what) {
  EXPECT_TRUE(has(err, "unstable at step")) << err;
  EXPECT_TRUE(has(err, what)) << err;
  EXPECT_TRUE(has(err, "reduce numerics.dt")) << err;
  EXPECT_TRUE(has(err, "time step")) << err;
}

// Two grains resting on a floor under gravity, no walls at the sides.
void two_grains(Model& m, State& s) {
  m = empty_model(1e7, 30, true);
  m.gravity[1] = -9.81;
  m.numerics.damping = 0.2;
  m.walls.push_back(plane(0, 0, 0, 0, 1, 0));
  add_sphere(m, 0.001);
  add_sphere(m, 0.001);
  ASSERT_EQ(finalize_model(m), "");
  init_state(m, s);
  s.x = {0.0, 0.0021};
  s.y = {0.001, 0.001};
  choose_time_step(m, s);
}

TEST(StabilityGuard, HealthyStatePasses) {
  Model m;
  State s;
  two_grains(m, s);
  GuardState g;
  for (int k = 0; k < 2000; ++k) {
    step(m, s);
    if (k % 100 == 0) {
      ASSERT_EQ(check_stability(m, s, g), "") << k;
    }
  }
}

TEST(StabilityGuard, NonFinitePositionVelocityForceAndWall) {
  Model m;
  State s0;
  two_grains(m, s0);
  for (int which = 0; which < 7; ++which) {
    State s = s0;
    step(m, s);
    switch (which) {
      case 0: s.x[1] = kNaN; break;
      case 1: s.vy[0] = kInf; break;
      case 2: s.wz[1] = -kInf; break;
      case 3: s.fx[0] = kNaN; break;
      case 4: s.tz[1] = kNaN; break;
      case 5: s.wall_fy[0] = kNaN; break;
      case 6: s.wall_dy[0] = kInf; break;
    }
    GuardState g;
    const std::string err = check_stability(m, s, g);
    expect_clear(err, "non-finite");
    EXPECT_TRUE(has(err, "stable estimate")) << err;
  }
}

TEST(StabilityGuard, GrainLeavingTheDomain) {
  Model m;
  State s;
  two_grains(m, s);
  step(m, s);
  s.y[1] = m.domain_hi[1] + 0.01;
  GuardState g;
  const std::string err = check_stability(m, s, g);
  expect_clear(err, "grain 1 left the domain");
}

TEST(StabilityGuard, OverlapBeyondTheLimitNamesThePair) {
  Model m;
  State s;
  two_grains(m, s);
  s.x[1] = 0.0011;  // centres 1.1 R apart: overlap 0.9 R
  step(m, s);
  GuardState g;
  const std::string err = check_stability(m, s, g);
  expect_clear(err, "exceeds numerics.max_overlap_ratio 0.5");
  EXPECT_TRUE(has(err, "between grains 0 and 1")) << err;
  // a NaN overlap diagnostic counts as exceeded, never as healthy
  State t = s;
  t.max_overlap_ratio = kNaN;
  GuardState g2;
  EXPECT_NE(check_stability(m, t, g2), "");
}

TEST(StabilityGuard, KineticEnergyGrowingWithoutASource) {
  Model m = empty_model();  // no gravity, no walls: nothing may add energy
  add_sphere(m, 0.001);
  add_sphere(m, 0.001);
  ASSERT_EQ(finalize_model(m), "");
  State s;
  init_state(m, s);
  s.x = {0, 0.01};
  s.vx = {1e-3, -1e-3};
  choose_time_step(m, s);
  GuardState g;
  std::string err;
  int checks = 0;
  while (err.empty() && checks < 10) {
    err = check_stability(m, s, g);
    ++checks;
    for (double* v : {&s.vx[0], &s.vx[1]}) *v *= 2;  // energy x4 between checks
  }
  expect_clear(err, "kinetic energy");
  // the first check sets the reference; energy x4 exceeds the cumulative bound (twice the energy
  // present at the first check plus the sources' work) at the second
  EXPECT_EQ(checks, 2);
}

TEST(StabilityGuard, FallingUnderGravityIsNotAnUnexplainedGrowth) {
  Model m = empty_model();
  m.gravity[1] = -9.81;
  add_sphere(m, 0.001);
  ASSERT_EQ(finalize_model(m), "");
  State s;
  init_state(m, s);
  choose_time_step(m, s);
  GuardState g;
  for (int k = 0; k < 5000; ++k) {
    step(m, s);
    if (k % 100 == 0) {
      ASSERT_EQ(check_stability(m, s, g), "") << k;
    }
  }
  EXPECT_LT(s.y[0], -1e-6);  // it did fall
}

TEST(StabilityGuard, GrainCrossingMoreThanARadiusPerStep) {
  Model m;
  State s;
  two_grains(m, s);
  s.vx[0] = 2 * m.r_min / s.dt;  // two radii per step: tunnelling
  GuardState g;
  expect_clear(check_stability(m, s, g), "more than the smallest radius");
}

// Quick subset of the stress suite: the time step swept through the stability limit on a dense
// packing. Below the estimate every run passes; far above it every run is stopped by the guard,
// and no run ends with a non-finite or silently absurd state.
TEST(StabilityStress, TimeStepSweepIsAlwaysCaught) {
  Model m0;
  State s0;
  ASSERT_NO_FATAL_FAILURE(dense_box(m0, s0, 150, true));
  const double est = stable_dt(m0, s0);
  for (double f : {0.1, 0.5, 1.0, 2.0, 5.0, 20.0}) {
    Model m = m0;
    m.numerics.damping = 0;
    State s = s0;
    s.dt = f * est;
    GuardState g;
    std::string err;
    int k = 0;
    for (; k < 20000 && err.empty(); ++k) {
      step(m, s);
      if (k % m.numerics.guard_interval == 0) err = check_stability(m, s, g);
    }
    if (err.empty()) err = check_stability(m, s, g);
    if (err.empty()) {
      // completed: the final state must be sane (the guard did not miss a blow-up)
      GuardState g2;
      EXPECT_EQ(check_stability(m, s, g2), "") << "f=" << f;
      EXPECT_TRUE(std::isfinite(kinetic_energy(m, s)));
      // the soft box (E_c = 1 MPa, 10 g) has physical overlaps of about 5% of the smallest
      // radius; a blow-up missed by the guard would be far above 10%
      EXPECT_LE(s.max_overlap_ratio, 0.1) << "f=" << f;
    } else {
      expect_clear(err, "");
    }
    if (f <= 0.5) {
      EXPECT_EQ(err, "") << "f=" << f;
    }
    if (f >= 5) {
      EXPECT_NE(err, "") << "f=" << f << " ran " << k << " steps";
    }
  }
}

// Grains generated overlapping: either pushed apart without a blow-up or stopped by the guard.
TEST(StabilityStress, OverlappingStartIsResolvedOrReported) {
  for (double ov : {0.1, 0.4, 0.9}) {
    Model m = empty_model(1e7, 30, true);
    m.numerics.damping = 0.1;
    for (int i = 0; i < 10; ++i) add_sphere(m, 0.001);
    ASSERT_EQ(finalize_model(m), "");
    State s;
    init_state(m, s);
    for (int i = 0; i < 10; ++i) s.x[i] = i * 0.002 * (1 - ov / 2);  // overlap ov R between neighbours
    choose_time_step(m, s);
    GuardState g;
    std::string err;
    for (int k = 0; k < 5000 && err.empty(); ++k) {
      step(m, s);
      if (k % 100 == 0) err = check_stability(m, s, g);
    }
    if (ov > 0.5) {
      expect_clear(err, "overlap");
    } else {
      EXPECT_EQ(err, "") << "ov=" << ov;
    }
    for (int i = 0; i < 10; ++i) {
      ASSERT_TRUE(std::isfinite(s.x[i] + s.vx[i]));
    }
  }
}

// Property test: random tiny scenes either complete with a sane state or fail with a clear error.
TEST(StabilityStress, RandomScenesCompleteOrFailClearly) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  int failed = 0, completed = 0;
  for (int seed = 0; seed < 40; ++seed) {
    Model m;
    m.material.E_c = std::pow(10, 3 + 8 * u(rng));
    m.numerics.damping = 0.9 * u(rng);
    const double r = std::pow(10, -4 + 2 * u(rng)), ratio = 1 + 9 * u(rng);
    const std::size_t n = 2 + static_cast<std::size_t>(60 * u(rng));
    const double L = 12 * r * ratio * std::sqrt(n * 1.0) / 3;
    GenerateParams gp;
    gp.count = n; gp.r_lo = r; gp.r_hi = r * ratio; gp.seed = seed + 1; gp.planar = true;
    gp.lo[0] = 0; gp.hi[0] = L; gp.lo[1] = 0; gp.hi[1] = L;
    gp.lo[2] = -r * ratio; gp.hi[2] = r * ratio;
    Generated gen = generate_grains(gp);
    if (!gen.error.empty()) continue;
    for (double ri : gen.r) add_sphere(m, ri, kDofPlanar);
    m.walls.push_back(plane(0, 0, 0, 0, 1, 0));
    m.walls.push_back(plane(0, 0, 0, 1, 0, 0));
    m.walls.push_back(plane(L, 0, 0, -1, 0, 0));
    m.domain_lo[0] = -L; m.domain_hi[0] = 2 * L;
    m.domain_lo[1] = -L; m.domain_hi[1] = 3 * L;
    m.domain_lo[2] = -2 * r * ratio; m.domain_hi[2] = 2 * r * ratio;
    ASSERT_EQ(finalize_model(m), "");
    State s;
    init_state(m, s);
    s.x = gen.x; s.y = gen.y; s.z = gen.z;
    const double v0 = std::pow(10, -2 + 3 * u(rng));
    for (std::size_t i = 0; i < n; ++i) { s.vx[i] = v0 * (u(rng) - 0.5); s.vy[i] = v0 * (u(rng) - 0.5); }
    s.dt = std::pow(10, -1 + std::log10(200.0) * u(rng)) * stable_dt(m, s);
    GuardState g;
    std::string err;
    for (int k = 0; k < 3000 && err.empty(); ++k) {
      step(m, s);
      if (k % 100 == 0) err = check_stability(m, s, g);
    }
    if (err.empty()) err = check_stability(m, s, g);  // the steps after the last check
    if (err.empty()) {
      for (std::size_t i = 0; i < n; ++i) {
        ASSERT_TRUE(std::isfinite(s.x[i] + s.y[i] + s.vx[i] + s.vy[i]));
      }
      ++completed;
    } else {
      expect_clear(err, "");
      ++failed;
    }
  }
  EXPECT_GT(completed, 0);
  EXPECT_GT(failed, 0);
}

}  // namespace
}  // namespace dem
