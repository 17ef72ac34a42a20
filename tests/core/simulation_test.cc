// simulation_test.cc: conserved quantities, determinism, kernel specialisations, the guard.
#include "core/simulation.h"
#include "core/state_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <limits>
#include <random>
#include <stdexcept>

#include "core/neighbor_list.h"
#include "core/stability.h"
#include "tests/core/test_scenes.h"

namespace dem {
namespace {
using namespace dem::testing;

// 1000 spheres with random velocities in a closed 3D box: frictionless, undamped, no rolling.
void gas_box(Model& m, State& s, bool walls, bool friction) {
  m = empty_model(1e6, friction ? 30 : 0, friction);
  const double r = 0.001, L = 0.03;
  GenerateParams gp;
  gp.count = 1000; gp.r_lo = 0.8 * r; gp.r_hi = 1.2 * r; gp.seed = 3;
  for (int k = 0; k < 3; ++k) { gp.lo[k] = 0; gp.hi[k] = L; }
  Generated g = generate_grains(gp);
  ASSERT_EQ(g.error, "");
  for (double ri : g.r) add_sphere(m, ri);
  if (walls) {
    for (int k = 0; k < 3; ++k) {
      double n0[3] = {0, 0, 0};
      n0[k] = 1;
      m.walls.push_back(plane(0, 0, 0, n0[0], n0[1], n0[2], 0));
      m.walls.push_back(plane(k == 0 ? L : 0, k == 1 ? L : 0, k == 2 ? L : 0, -n0[0], -n0[1], -n0[2], 0));
    }
  }
  for (int k = 0; k < 3; ++k) { m.domain_lo[k] = walls ? -0.005 : -1; m.domain_hi[k] = walls ? L + 0.005 : 1; }
  ASSERT_EQ(finalize_model(m), "");
  init_state(m, s);
  s.x = g.x; s.y = g.y; s.z = g.z;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd(0, 0.05);
  for (std::size_t i = 0; i < m.size(); ++i) {
    s.vx[i] = nd(rng); s.vy[i] = nd(rng); s.vz[i] = nd(rng);
    if (friction) { s.wx[i] = 10 * nd(rng); s.wz[i] = 10 * nd(rng); }
  }
  s.dt = 0.1 * pwave_dt(m);
}

TEST(Energy, UndampedFrictionlessBoxConservesEnergy) {
  // total energy (kinetic + elastic) within 1e-3 relative over 1e5 steps
  Model m;
  State s;
  ASSERT_NO_FATAL_FAILURE(gas_box(m, s, true, false));
  const double e0 = kinetic_energy(m, s) + elastic_energy(m, s);
  double worst = 0;
  for (int k = 0; k < 100000; ++k) {
    step(m, s);
    if (k % 1000 == 999) {
      // leapfrog velocities lag half a step; the drift test uses the same staggering throughout
      const double e = kinetic_energy(m, s) + elastic_energy(m, s);
      worst = std::max(worst, std::abs(e - e0) / e0);
    }
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(s.rebuilds, 5);  // the gas moved: lists were rebuilt and history carried
}

TEST(Momentum, ConservedToRoundingWithoutWalls) {
  Model m;
  State s;
  ASSERT_NO_FATAL_FAILURE(gas_box(m, s, false, true));
  auto momentum = [&](int k) {
    double p = 0;
    for (std::size_t i = 0; i < m.size(); ++i)
      p += m.mass[i] * (k == 0 ? s.vx[i] : k == 1 ? s.vy[i] : s.vz[i]);
    return p;
  };
  double p0[3], scale = 0;
  for (int k = 0; k < 3; ++k) p0[k] = momentum(k);
  for (std::size_t i = 0; i < m.size(); ++i) scale += m.mass[i] * 0.05;
  int64_t touched = 0;
  for (int k = 0; k < 5000; ++k) { step(m, s); touched += s.contacts; }
  ASSERT_GT(touched, 100);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(momentum(k), p0[k], 1e-12 * scale);
}

TEST(Orientation, FreeSpinTurnsTheQuaternionByTheExactAngle) {
  // a lone 3D grain spinning at a constant w (no contact, gravity or damping) must have turned
  // by the angle |w| t about w after n steps: q = (cos(|w| t / 2), sin(|w| t / 2) w / |w|) from
  // the identity, to 1e-13 after 2,000 steps (rounding, about 1e-16 a step). Two spins: 0.01 rad
  // a step (the Taylor series of the half angle) and 0.3 rad a step (std::sin and std::cos), in
  // the vectorised loops and in the per-grain loop.
  for (double per_step : {0.01, 0.3}) {
    for (bool scalar : {false, true}) {
      Model m = empty_model();
      add_sphere(m, 0.001, 0);
      ASSERT_EQ(finalize_model(m), "");
      State s;
      init_state(m, s);
      s.dt = 1e-5;
      const double ax = 2.0 / 7, ay = -3.0 / 7, az = 6.0 / 7;  // a unit axis
      const double w = per_step / s.dt;
      s.wx[0] = w * ax; s.wy[0] = w * ay; s.wz[0] = w * az;
      const int n = 2000;
      set_scalar_loops(scalar);
      steps(m, s, n);
      set_scalar_loops(false);
      const double half = 0.5 * std::sqrt(s.wx[0] * s.wx[0] + s.wy[0] * s.wy[0] +
                                           s.wz[0] * s.wz[0]) * s.dt * n;
      const std::string what = "per step " + std::to_string(per_step) +
                               (scalar ? " per-grain loop" : " vectorised loop");
      EXPECT_NEAR(s.qw[0], std::cos(half), 1e-13) << what;
      EXPECT_NEAR(s.qx[0], std::sin(half) * ax, 1e-13) << what;
      EXPECT_NEAR(s.qy[0], std::sin(half) * ay, 1e-13) << what;
      EXPECT_NEAR(s.qz[0], std::sin(half) * az, 1e-13) << what;
      // no turn, no change: a grain at rest keeps its orientation to the bit
      State r;
      init_state(m, r);
      r.dt = s.dt;
      r.qw[0] = 0.6; r.qx[0] = 0.0; r.qy[0] = 0.8; r.qz[0] = 0.0;
      set_scalar_loops(scalar);
      steps(m, r, 10);
      set_scalar_loops(false);
      EXPECT_EQ(r.qw[0], 0.6) << what;
      EXPECT_EQ(r.qy[0], 0.8) << what;
    }
  }
}

TEST(Determinism, SameHashForAnyThreadCount) {
  // each grain adds its contributions in pair order whatever the threads' division: 2, 3 and 4
  // threads (more than the cores, too), and a thread count changed in the middle of the run
  // (a new division of the same list), give bitwise the state of one thread
  for (bool planar : {true, false}) {
    uint64_t h1 = 0;
    for (int t : {1, 2, 3, 4, -1}) {
      Model m;
      State s;
      ASSERT_NO_FATAL_FAILURE(dense_box(m, s, planar ? 800 : 500, planar));
      m.numerics.threads = t > 0 ? t : 2;
      m.numerics.rolling = true;
      for (int k = 0; k < 1000; ++k) {
        if (t < 0) m.numerics.threads = 1 + (k / 100) % 3;  // 1, 2, 3, 1, ...
        step(m, s);
        if (k == 0 && m.numerics.threads > 1) {  // the division has crossing pairs to exercise
          EXPECT_GT(s.pairs.cross.size(), 0u) << "threads=" << t;
        }
      }
      if (t == 1) h1 = state_hash(s);
      else EXPECT_EQ(state_hash(s), h1) << "planar=" << planar << " threads=" << t;
    }
  }
}

TEST(Determinism, MoreThreadsThanGrainsAndPairs) {
  // 6 grains on 8 threads: most ranges are empty, one holds everything or nothing; a gas with
  // walls, so that grains also meet walls and lists are rebuilt; same state as one thread
  uint64_t h[2];
  for (int t : {1, 8}) {
    Model m = empty_model(1e6, 30, true);
    for (int k = 0; k < 6; ++k) add_sphere(m, 0.001);
    m.walls.push_back(plane(0, 0, 0, 0, 1, 0));
    m.gravity[1] = -9.81;
    m.numerics.threads = t;
    ASSERT_EQ(finalize_model(m), "");
    State s;
    init_state(m, s);
    for (int k = 0; k < 6; ++k) { s.x[k] = 0.0019 * k; s.y[k] = 0.0012 + 0.0005 * (k % 2); s.vx[k] = 0.01 * (k - 2.5); }
    choose_time_step(m, s);
    for (int k = 0; k < 3000; ++k) step(m, s);
    EXPECT_GT(s.rebuilds, 1);
    h[t == 1 ? 0 : 1] = state_hash(s);
  }
  EXPECT_EQ(h[0], h[1]);
}

TEST(Determinism, LayerStateSteppedByAnotherModelFirst) {
  // a restored layer state stepped once by a copy of its model that is not planar (the 3D
  // kernel, whose division sizes the per-pair torques for crossing pairs only: none on one
  // thread), then by the planar model on the same list: the layer's step must size them again
  // rather than write past them. The two kernels keep the shear history in different layouts
  // (state.h), so such a state is only required to stay finite.
  Model m;
  State s0;
  ASSERT_NO_FATAL_FAILURE(dense_box(m, s0, 800, true));
  m.numerics.rolling = true;
  State s;
  ASSERT_TRUE(deserialize_state(serialize_state(s0), s));
  Model other = m;
  other.planar = false;
  step(other, s);
  const int64_t rebuilds = s.rebuilds;
  step(m, s);
  ASSERT_EQ(s.rebuilds, rebuilds);  // the same list: only the step can notice the sizes
  ASSERT_EQ(s.pairs.ti_z.size(), s.pairs.size());
  ASSERT_EQ(s.pairs.tj_z.size(), s.pairs.size());
  for (int k = 0; k < 50; ++k) step(m, s);
  for (std::size_t i = 0; i < m.size(); ++i)
    ASSERT_TRUE(std::isfinite(s.x[i]) && std::isfinite(s.y[i]) && std::isfinite(s.wz[i])) << i;
}

TEST(Specialisation, PlanarKernelMatchesGeneralKernel) {
  // the one-grain-layer kernel must give the general 3D kernel's result (rolling on and off,
  // damping on and off), to 1e-8 of the grain size after 1000 steps of a dense packing
  // (rounding differences grow chaotically in a dense packing, ~1e-13 m here by then; any
  // difference in the physics shows at once at 1e-9 relative or more)
  for (bool rolling : {true, false}) {
    for (double damping : {0.0, 0.2}) {
      Model m;
      State a, b;
      ASSERT_NO_FATAL_FAILURE(dense_box(m, a, 300, true));
      m.numerics.rolling = rolling;
      m.numerics.damping = damping;
      // start both from the settled positions with no contact history (the planar kernel keeps
      // the tangential spring as a scalar along t, the general one as a vector)
      a.pairs = PairList{};
      a.wall_pairs = WallPairList{};
      a.max_disp2 = std::numeric_limits<double>::infinity();
      b = a;
      for (int k = 0; k < 1000; ++k) step(m, a);
      set_force_general_kernel(true);
      EXPECT_NE(step_variant(m).find("3d"), std::string::npos);
      for (int k = 0; k < 1000; ++k) step(m, b);
      set_force_general_kernel(false);
      double worst = 0;
      for (std::size_t i = 0; i < m.size(); ++i)
        worst = std::max({worst, std::abs(a.x[i] - b.x[i]), std::abs(a.y[i] - b.y[i]),
                          std::abs(a.rot_z[i] - b.rot_z[i]) * m.radius[i]});
      EXPECT_LT(worst, 1e-8 * 0.002) << "rolling=" << rolling << " damping=" << damping;
      EXPECT_GT(a.contacts, 200);
    }
  }
}

// Every array of the state that a step writes, byte for byte (state_hash leaves some out).
// Every array of the two states to the bit; with spring_zero_signs, the pairs' tangential springs
// by value instead (the frictionless pass stores +0 where the general law's cap of eq. 4 leaves
// a spring of -0: zeros of either sign, which nothing downstream tells apart)
void expect_same_state(const State& a, const State& b, const std::string& what,
                       bool spring_zero_signs = false) {
  auto same = [&](const std::vector<double>& u, const std::vector<double>& v, const char* name) {
    ASSERT_EQ(u.size(), v.size()) << what << " " << name;
    const bool by_value = spring_zero_signs && name[0] == 'f' && name[1] == 's';
    std::size_t differ = 0, first = u.size();
    for (std::size_t k = 0; k < u.size(); ++k)
      if (by_value ? u[k] != v[k] : std::memcmp(&u[k], &v[k], sizeof(double)) != 0) {
        ++differ;
        first = std::min(first, k);
      }
    EXPECT_EQ(differ, 0u) << what << " " << name << ": first at " << first;
  };
  same(a.x, b.x, "x"); same(a.y, b.y, "y"); same(a.z, b.z, "z");
  same(a.vx, b.vx, "vx"); same(a.vy, b.vy, "vy"); same(a.vz, b.vz, "vz");
  same(a.wx, b.wx, "wx"); same(a.wy, b.wy, "wy"); same(a.wz, b.wz, "wz");
  same(a.qw, b.qw, "qw"); same(a.qx, b.qx, "qx"); same(a.qy, b.qy, "qy"); same(a.qz, b.qz, "qz");
  same(a.rot_z, b.rot_z, "rot_z");
  same(a.fx, b.fx, "fx"); same(a.fy, b.fy, "fy"); same(a.fz, b.fz, "fz");
  same(a.tx, b.tx, "tx"); same(a.ty, b.ty, "ty"); same(a.tz, b.tz, "tz");
  same(a.wall_fx, b.wall_fx, "wall_fx"); same(a.wall_fy, b.wall_fy, "wall_fy");
  same(a.wall_fz, b.wall_fz, "wall_fz");
  const PairList &p = a.pairs, &q = b.pairs;
  ASSERT_EQ(p.i, q.i) << what;
  ASSERT_EQ(p.j, q.j) << what;
  same(p.fs_x, q.fs_x, "fs_x"); same(p.fs_y, q.fs_y, "fs_y"); same(p.fs_z, q.fs_z, "fs_z");
  same(p.m_x, q.m_x, "m_x"); same(p.m_y, q.m_y, "m_y"); same(p.m_z, q.m_z, "m_z");
  same(p.m_tw, q.m_tw, "m_tw");
  same(p.n_x, q.n_x, "n_x"); same(p.n_y, q.n_y, "n_y"); same(p.n_z, q.n_z, "n_z");
  same(p.fn, q.fn, "fn");
  EXPECT_EQ(a.contacts, b.contacts) << what;
  EXPECT_EQ(a.max_overlap_ratio, b.max_overlap_ratio) << what;
  EXPECT_EQ(a.rebuilds, b.rebuilds) << what;
}

TEST(Specialisation, VectorLoopsMatchScalarLoopsToTheBit) {
  // the vectorised branch-free passes (AVX2 or wider builds) must give the per-pair loops with
  // branches to the bit: every state array after 400 steps of a dense box whose wall pushes in
  // fast enough that contacts slide, roll and open, in the layer and in 3D, with and without
  // rolling resistance and twisting, damped or not, on one and two threads. A portable build has
  // no vectorised pass: both runs then take the same loops and the test checks nothing more.
  for (bool planar : {true, false}) {
    Model m0;
    State s0;
    ASSERT_NO_FATAL_FAILURE(dense_box(m0, s0, planar ? 300 : 250, planar));
    // variants: 0 rolling, 1 none, 2 rolling and twisting, 3 rolling with the smaller radius in
    // eq. 6 and no damping, 4 twisting with the smaller radius, 5 the elastic moment law with
    // twisting, 6 the total moment law with twisting, 7 (the layer only) the normal dashpot, 8
    // (3D only) no friction and no rolling: the normal force alone (NormalPassPair); 9-11 (3D
    // only) frictionless walls (the wall pass without eq. 2: WallArrays::frictionless) with
    // rolling, without rolling, with rolling and twisting; 12 (3D only) rolling and twisting
    // with frictionless walls but the pushing one (the general wall pass: every wall must be
    // frictionless for the other)
    for (int variant = 0; variant < 13; ++variant) {
      if ((variant == 7 && !planar) || (variant >= 8 && planar)) continue;
      const bool smooth_walls = variant >= 9 && variant <= 11;
      for (int threads : {1, 2}) {
        Model m = m0;
        if (variant == 7) m.numerics.contact_damping = 0.2;
        if (variant == 8) m.material.friction_deg = 0;
        if (variant >= 9)
          for (std::size_t w = 0; w < m.walls.size(); ++w)
            if (variant != 12 || w != 1) m.walls[w].friction_deg = 0;
        m.numerics.rolling = variant != 1 && variant != 8 && variant != 10;
        m.numerics.twisting = variant == 2 || (variant >= 4 && variant != 9 && variant != 10);
        if (variant == 5) m.numerics.rolling_law = RollingLaw::kElastic;
        if (variant == 6) m.numerics.rolling_law = RollingLaw::kTotal;
        m.numerics.damping = variant == 3 ? 0.0 : 0.2;
        m.numerics.threads = threads;
        const bool min_radius = variant == 3 || variant == 4;
        if (min_radius) m.numerics.rolling_limit_radius = RollingLimitRadius::kMin;
        ASSERT_EQ(finalize_model(m), "");
        const std::string what = std::string(planar ? "layer" : "3d") + " variant " +
                                 std::to_string(variant) + " threads " + std::to_string(threads);
        State a = s0, b = s0;
        auto hook = [](State& st) { st.wall_vx[1] = 0.05; };  // the x = 0 wall pushes in
        set_scalar_loops(true);
        EXPECT_FALSE(step_vector_loops(m)) << what;
        steps(m, a, 400, hook);
        set_scalar_loops(false);
        const bool vector = step_vector_loops(m);
        steps(m, b, 400, hook);
        ASSERT_NO_FATAL_FAILURE(expect_same_state(a, b, what, variant == 8));
        // the grain-wall contacts: the normal force, the moments and the normal to the bit, the
        // spring and the force on the wall too but with frictionless walls, by value there:
        // without eq. 2 the wall pass stores +0 where the general law's zero cap leaves zeros of
        // either sign (some -0 in the per-pair loop's run and none in the pass's show that the
        // pass without eq. 2 ran)
        const WallPairList &wa = a.wall_pairs, &wb = b.wall_pairs;
        ASSERT_EQ(wa.g, wb.g) << what;
        ASSERT_EQ(wa.w, wb.w) << what;
        std::size_t wall_touching = 0, wall_moments = 0, spring_minus_zeros = 0;
        for (std::size_t k = 0; k < wa.size(); ++k) {
          EXPECT_EQ(std::memcmp(&wa.fn[k], &wb.fn[k], sizeof(double)), 0) << what << " wall fn " << k;
          for (auto v : {&WallPairList::m_x, &WallPairList::m_y, &WallPairList::m_z,
                          &WallPairList::m_tw, &WallPairList::n_x, &WallPairList::n_y,
                          &WallPairList::n_z})
            EXPECT_EQ(std::memcmp(&(wa.*v)[k], &(wb.*v)[k], sizeof(double)), 0)
                << what << " wall moment or normal " << k;
          for (auto v : {&WallPairList::fs_x, &WallPairList::fs_y, &WallPairList::fs_z,
                          &WallPairList::f_x, &WallPairList::f_y, &WallPairList::f_z}) {
            if (smooth_walls)
              EXPECT_EQ((wa.*v)[k], (wb.*v)[k]) << what << " wall spring or force " << k;
            else
              EXPECT_EQ(std::memcmp(&(wa.*v)[k], &(wb.*v)[k], sizeof(double)), 0)
                  << what << " wall spring or force " << k;
          }
          wall_touching += wb.fn[k] > 0;
          wall_moments += wb.m_x[k] != 0 || wb.m_y[k] != 0 || wb.m_z[k] != 0;
          if (smooth_walls) {
            for (double f : {wb.fs_x[k], wb.fs_y[k], wb.fs_z[k]}) {
              EXPECT_EQ(f, 0.0) << what;
              EXPECT_FALSE(std::signbit(f)) << what << " wall spring " << k;
            }
            for (double f : {wa.fs_x[k], wa.fs_y[k], wa.fs_z[k]}) spring_minus_zeros += std::signbit(f);
          }
        }
        EXPECT_GT(wall_touching, 10u) << what;
        if (smooth_walls) {
          EXPECT_GT(spring_minus_zeros, 0u) << what;
        }
        if (m.numerics.rolling) {
          EXPECT_GT(wall_moments, 10u) << what;  // the walls' moments of eq. 5 were exercised
        }
        // the vectorised passes did run where the build has 4-wide vectors (core/simulation.cc,
        // kVectorLoops); on one thread neither 3D loop stores per-pair torques, on two both size
        // them for every pair (the pass stores them all, the per-pair loop the crossing pairs')
#if defined(__AVX2__)
        EXPECT_TRUE(vector) << what;
#endif
        if (!planar) {
          EXPECT_EQ(b.pairs.ti_x.size(), threads > 1 ? b.pairs.size() : 0u) << what;
        }
        // the caps of eqs. 4 and 6 were reached, and contacts opened: the selects of every branch
        // of the law were taken both ways
        int sliding = 0, rolling_capped = 0, apart = 0;
        for (std::size_t k = 0; k < b.pairs.size(); ++k) {
          const double fn = b.pairs.fn[k];
          if (fn == 0) { ++apart; continue; }
          const double fs2 = b.pairs.fs_x[k] * b.pairs.fs_x[k] + b.pairs.fs_y[k] * b.pairs.fs_y[k] +
                             b.pairs.fs_z[k] * b.pairs.fs_z[k];
          const double cap = fn * m.tan_mu;
          if (fs2 >= 0.999999 * cap * cap) ++sliding;
          const double mm = std::sqrt(b.pairs.m_x[k] * b.pairs.m_x[k] + b.pairs.m_y[k] * b.pairs.m_y[k] +
                                      b.pairs.m_z[k] * b.pairs.m_z[k]);
          const double ri = m.radius[b.pairs.i[k]], rj = m.radius[b.pairs.j[k]];
          const double rr = min_radius ? std::min(ri, rj) : 0.5 * (ri + rj);
          if (m.numerics.rolling && mm >= 0.999999 * m.material.eta * rr * fn) ++rolling_capped;
        }
        EXPECT_GT(sliding, 0) << what;
        EXPECT_GT(apart, 0) << what;
        if (m.numerics.rolling) {
          EXPECT_GT(rolling_capped, 0) << what;
        }
        EXPECT_GT(b.contacts, int64_t(m.size() / 2)) << what;
      }
    }
  }
}

TEST(Orientation, UntrackedOrientationsStayAndChangeNothingElse) {
  // Numerics::orientations = false: the spinning grains of a frictional 3D box keep their
  // orientations to the bit, and every other array of the state is that of the run that turns
  // them (the orientations act on nothing), in the vectorised and the per-grain loops, on one
  // and two threads
  Model m0;
  State s0;
  ASSERT_NO_FATAL_FAILURE(gas_box(m0, s0, true, true));
  for (bool scalar : {false, true}) {
    for (int threads : {1, 2}) {
      const std::string what = std::string(scalar ? "per-grain loop" : "vectorised loop") +
                               " threads " + std::to_string(threads);
      Model tracked = m0, untracked = m0;
      tracked.numerics.threads = untracked.numerics.threads = threads;
      untracked.numerics.orientations = false;
      State a = s0, b = s0;
      set_scalar_loops(scalar);
      steps(tracked, a, 300);
      steps(untracked, b, 300);
      set_scalar_loops(false);
      std::size_t turned = 0;
      for (std::size_t i = 0; i < m0.size(); ++i) {
        turned += a.qw[i] != 1.0;
        EXPECT_EQ(b.qw[i], 1.0) << what;
        EXPECT_EQ(b.qx[i], 0.0) << what;
        EXPECT_EQ(b.qy[i], 0.0) << what;
        EXPECT_EQ(b.qz[i], 0.0) << what;
      }
      EXPECT_GT(turned, m0.size() / 2) << what;
      b.qw = a.qw; b.qx = a.qx; b.qy = a.qy; b.qz = a.qz;
      ASSERT_NO_FATAL_FAILURE(expect_same_state(a, b, what));
    }
  }
}

TEST(Specialisation, ZeroOverlapIsNoContactInBothLoops) {
  // two grains whose centre distance rounds to the sum of their radii while its square is below
  // the sum's square: no overlap, so no contact (eq. 1: U > 0) in either loop. The per-pair loop
  // once took it for a contact of zero force, stored its normal and kept it when the pair opened
  // (its reset is skipped for a pair of zero force), while the vectorised pass zeroed it
  for (bool planar : {true, false}) {
    Model m = empty_model(1e7, 30, true);
    const double r = 0.0012;
    add_sphere(m, r, planar ? kDofPlanar : 0);
    add_sphere(m, r, planar ? kDofPlanar : 0);
    if (planar) { m.domain_lo[2] = -r; m.domain_hi[2] = r; }
    ASSERT_EQ(finalize_model(m), "");
    State s0;
    init_state(m, s0);
    s0.x[1] = 0.00239849885229027;
    s0.y[1] = 8.487199515892164e-05;
    s0.vx[1] = 0.01;  // moving apart
    s0.dt = 1e-6;
    // the squares rounded apart (volatile: no fused multiply-add in this file's build, as in
    // the engine's, which is built with -ffp-contract=off)
    const double rs = 2 * r;
    volatile double dx2 = s0.x[1] * s0.x[1], dy2 = s0.y[1] * s0.y[1], rs2 = rs * rs;
    const double d2 = dx2 + dy2;
    ASSERT_LT(d2, rs2);
    ASSERT_EQ(std::sqrt(d2), rs);
    State a = s0, b = s0;
    set_scalar_loops(true);
    step(m, a);
    set_scalar_loops(false);
    step(m, b);
    ASSERT_EQ(a.pairs.size(), 1u);
    EXPECT_EQ(a.contacts, 0) << (planar ? "layer" : "3d");
    EXPECT_EQ(b.contacts, 0) << (planar ? "layer" : "3d");
    set_scalar_loops(true);
    for (int k = 0; k < 2; ++k) step(m, a);
    set_scalar_loops(false);
    for (int k = 0; k < 2; ++k) step(m, b);
    for (const State* st : {&a, &b}) {
      const PairList& p = st->pairs;
      EXPECT_EQ(p.fn[0], 0.0);
      // every history value +0.0, the stored normal included
      for (const std::vector<double>* v : {&p.fs_x, &p.fs_y, &p.fs_z, &p.m_x, &p.m_y, &p.m_z, &p.n_x, &p.n_y, &p.n_z}) {
        if (v->empty()) continue;
        EXPECT_TRUE((*v)[0] == 0.0 && !std::signbit((*v)[0])) << (planar ? "layer " : "3d ") << (*v)[0];
      }
    }
    ASSERT_NO_FATAL_FAILURE(expect_same_state(a, b, planar ? "layer" : "3d"));
  }
}

TEST(Determinism, OneThreadStepsInsideTheCallersParallelRegion) {
  // a caller may step several states at once on its own OpenMP threads, each state on one
  // thread: the step must not take the caller's thread numbers for its own (it did: thread 1 of
  // the caller skipped the work and waited for a second thread that never came)
  Model m;
  State s0;
  ASSERT_NO_FATAL_FAILURE(dense_box(m, s0, 300, true));
  m.numerics.threads = 1;
  State serial = s0;
  for (int k = 0; k < 200; ++k) step(m, serial);
  std::vector<State> st(2, s0);
#pragma omp parallel for num_threads(2)
  for (int q = 0; q < 2; ++q)
    for (int k = 0; k < 200; ++k) step(m, st[q]);
  for (const State& s : st) EXPECT_EQ(state_hash(s), state_hash(serial));
}

TEST(Determinism, StepsAsRepeatedStepWithAHookOnAnyThreadCount) {
  // steps(n, hook) must give bitwise the state of n times (hook, step()), on one thread and on
  // one team of 2 and 3 threads: the hook moves a wall that three grains ride on and, once,
  // forces a list rebuild, which thread 0 then does inside the team; run in pieces of 1, 7 and
  // the rest
  for (bool planar : {true, false}) {
    uint64_t ref = 0;
    int64_t ref_rebuilds = 0;
    for (int t : {0, 1, 2, 3}) {  // 0: step() one by one on one thread
      Model m;
      State s;
      ASSERT_NO_FATAL_FAILURE(dense_box(m, s, planar ? 800 : 400, planar));
      // three grains ride on the moving wall (first, middle, last: in different threads' ranges)
      for (std::size_t i : {std::size_t{0}, m.size() / 2, m.size() - 1}) m.attached_wall[i] = 1;
      ASSERT_EQ(finalize_model(m), "");
      ASSERT_EQ(m.attached_grains.size(), 3u);
      m.numerics.threads = std::max(t, 1);
      m.numerics.rolling = true;
      const int64_t rebuilds0 = s.rebuilds, step0 = s.step;
      auto hook = [step0](State& st) {
        const double k = double(st.step - step0);
        st.wall_vx[1] = 0.02 * std::min(1.0, k / 200);  // the x = 0 wall, ramped
        if (k == 300) st.max_disp2 = std::numeric_limits<double>::infinity();
      };
      if (t == 0) {
        for (int k = 0; k < 600; ++k) { hook(s); step(m, s); }
        ref = state_hash(s);
        ref_rebuilds = s.rebuilds - rebuilds0;
        EXPECT_GE(ref_rebuilds, 1);
        continue;
      }
      steps(m, s, 1, hook);
      steps(m, s, 7, hook);
      steps(m, s, 592, hook);
      steps(m, s, 0, hook);  // nothing
      EXPECT_EQ(s.step, step0 + 600);
      EXPECT_EQ(s.rebuilds - rebuilds0, ref_rebuilds) << "planar=" << planar << " threads=" << t;
      EXPECT_EQ(state_hash(s), ref) << "planar=" << planar << " threads=" << t;
    }
  }
}

TEST(Steps, AnExceptionOfTheHookEndsTheRunOfSteps) {
  // thrown on thread 0 of a team of two before the sixth step: five steps done, then thrown on
  // to the caller (an exception may not leave an OpenMP region)
  Model m;
  State s;
  ASSERT_NO_FATAL_FAILURE(dense_box(m, s, 300, true));
  m.numerics.threads = 2;
  const int64_t step0 = s.step;
  EXPECT_THROW(steps(m, s, 100,
                     [&](State& st) {
                       if (st.step == step0 + 5) throw std::runtime_error("stop");
                     }),
               std::runtime_error);
  EXPECT_EQ(s.step, step0 + 5);
  steps(m, s, 10);  // the state steps on
  EXPECT_EQ(s.step, step0 + 15);
}

TEST(NeighborList, FindsEveryTouchingPairAsBruteForce) {
  Model m;
  State s;
  ASSERT_NO_FATAL_FAILURE(dense_box(m, s, 600, false));
  for (int k = 0; k < 2000; ++k) step(m, s);
  std::size_t brute = 0;
  for (std::size_t i = 0; i < m.size(); ++i)
    for (std::size_t j = i + 1; j < m.size(); ++j) {
      const double dx = s.x[j] - s.x[i], dy = s.y[j] - s.y[i], dz = s.z[j] - s.z[i];
      const double rs = m.radius[i] + m.radius[j];
      if (dx * dx + dy * dy + dz * dz < rs * rs) ++brute;
    }
  // forces were computed at the positions before the last move: recompute by stepping 0 time
  State t = s;
  t.dt = 0;
  step(m, t);
  EXPECT_EQ(static_cast<std::size_t>(t.contacts), brute);
  EXPECT_GT(brute, 500u);
}

TEST(NeighborList, SkinChangesNoResult) {
  // every pair in contact is listed at any skin and the history is carried over a rebuild, so a
  // thinner or thicker skin set in the middle of a run (as the push does: quasi_static_skin) gives the
  // grains bitwise the same motion; only the pairs that are apart and the rebuilds differ
  for (int t : {1, 2}) {
    Model m;
    State a;
    ASSERT_NO_FATAL_FAILURE(dense_box(m, a, 800, true));
    m.numerics.rolling = true;
    m.numerics.threads = t;
    for (int k = 0; k < 300; ++k) step(m, a);
    State b = a, c = a;
    set_skin(m, b, 0.1 * m.r_mean);
    set_skin(m, c, 0.6 * m.r_mean);
    EXPECT_LT(b.pairs.size(), a.pairs.size());
    EXPECT_GT(c.pairs.size(), a.pairs.size());
    const int64_t ra = a.rebuilds, rb = b.rebuilds;
    for (int k = 0; k < 700; ++k) { step(m, a); step(m, b); step(m, c); }
    EXPECT_GT(b.rebuilds - rb, a.rebuilds - ra);  // the thin skin is rebuilt more often
    for (const State* o : {&b, &c}) {
      EXPECT_EQ(o->contacts, a.contacts);
      for (std::size_t i = 0; i < m.size(); ++i) {
        ASSERT_EQ(o->x[i], a.x[i]) << "threads " << t << " grain " << i;
        ASSERT_EQ(o->y[i], a.y[i]) << i;
        ASSERT_EQ(o->vx[i], a.vx[i]) << i;
        ASSERT_EQ(o->vy[i], a.vy[i]) << i;
        ASSERT_EQ(o->wz[i], a.wz[i]) << i;
      }
    }
  }
}

TEST(Stability, TooLargeTimeStepIsReportedNotNaN) {
  Model m;
  State s;
  ASSERT_NO_FATAL_FAILURE(dense_box(m, s, 400, true));
  m.numerics.damping = 0;
  s.dt = 20 * stable_dt(m, s);
  GuardState g;
  std::string err;
  for (int k = 0; k < 200000 && err.empty(); ++k) {
    step(m, s);
    if (k % m.numerics.guard_interval == 0) err = check_stability(m, s, g);
  }
  ASSERT_FALSE(err.empty()) << "the guard never fired";
  EXPECT_NE(err.find("unstable at step"), std::string::npos) << err;
  EXPECT_NE(err.find("stable estimate"), std::string::npos) << err;
}

TEST(Stability, StableSettlingPassesTheGuard) {
  Model m;
  State s;
  ASSERT_NO_FATAL_FAILURE(dense_box(m, s, 400, true));
  GuardState g;
  for (int k = 0; k < 20000; ++k) {
    step(m, s);
    if (k % m.numerics.guard_interval == 0) {
      ASSERT_EQ(check_stability(m, s, g), "") << k;
    }
  }
}

TEST(Model, RejectsBadMaterial) {
  Model m = empty_model();
  m.material.E_c = -1;
  add_sphere(m, 0.001);
  EXPECT_NE(finalize_model(m).find("E_c"), std::string::npos);
  Model m2 = empty_model();
  add_sphere(m2, 0.0);
  EXPECT_NE(finalize_model(m2).find("radius"), std::string::npos);
}

// Density scaling (Model::numerics.mass_scaling): the weight is unchanged, so a sphere resting on
// the floor keeps the static overlap m g / K_n, while the inertia grows, so the period of its
// vibration on the contact spring and the stable time step grow by sqrt(scaling).
TEST(MassScaling, KeepsStaticsAndStretchesTimeBySquareRoot) {
  const double R = 0.01, g = 9.81;
  auto run = [&](double scale, double* overlap, double* period, double* dt_est) {
    Model m = empty_model(1e7);
    m.numerics.mass_scaling = scale;
    m.gravity[1] = -g;
    add_sphere(m, R, kDofPlanar);
    m.walls.push_back(plane(0, 0, 0, 0, 1, 0));
    ASSERT_EQ(finalize_model(m), "");
    State s;
    init_state(m, s);
    const double kn = m.material.E_c * R;
    const double t0 = 2 * kPi * std::sqrt(m.mass[0] / kn);  // unscaled period [s]
    s.y[0] = R;  // touching, no overlap: it oscillates about the static overlap m g / K_n
    s.dt = t0 / 4000;
    // time between the first two upward zero crossings of vy gives the period
    double prev = 0, first = -1, second = -1, ymin = 1;
    for (int k = 0; k < 200000 && second < 0; ++k) {
      step(m, s);
      ymin = std::min(ymin, s.y[0]);
      if (prev < 0 && s.vy[0] >= 0) { if (first < 0) first = s.time; else second = s.time; }
      prev = s.vy[0];
    }
    *period = second - first;
    *overlap = R - ymin;  // oscillation from zero overlap reaches twice the static overlap
    *dt_est = stable_dt(m, s);
  };
  double ov1, p1, dt1, ov100, p100, dt100;
  ASSERT_NO_FATAL_FAILURE(run(1, &ov1, &p1, &dt1));
  ASSERT_NO_FATAL_FAILURE(run(100, &ov100, &p100, &dt100));
  Model m = empty_model(1e7);
  add_sphere(m, R);
  const double static_overlap = m.mass[0] * g / (m.material.E_c * R);
  EXPECT_NEAR(ov1 / (2 * static_overlap), 1.0, 0.01);
  EXPECT_NEAR(ov100 / (2 * static_overlap), 1.0, 0.01);  // weight not scaled
  EXPECT_NEAR(p100 / p1, 10.0, 0.05);                     // period x sqrt(100)
  EXPECT_NEAR(dt100 / dt1, 10.0, 1e-9);
}

TEST(MassScaling, BelowOneIsRejected) {
  Model m = empty_model(1e7);
  m.numerics.mass_scaling = 0.5;
  add_sphere(m, 0.01);
  EXPECT_NE(finalize_model(m).find("mass_scaling"), std::string::npos);
}

// The per-pair constants (PairList::kn) follow the model that steps the state: a state stepped
// by a stiffer model at once gets that model's K_n = E_c R (equal radii), not the stale one.
TEST(PairConstants, FollowTheSteppingModelsMaterial) {
  const double R = 0.01, U = 1e-4;
  auto model = [&](double E) {
    Model m = empty_model(E);
    add_sphere(m, R, kDofPlanar);
    add_sphere(m, R, kDofPlanar);
    EXPECT_EQ(finalize_model(m), "");  // a lambda that returns a value cannot ASSERT
    return m;
  };
  Model soft = model(1e7), stiff = model(2e7);
  ASSERT_FALSE(HasFailure());
  State s;
  init_state(soft, s);
  s.x[1] = 2 * R - U;
  s.dt = 1e-9;
  step(soft, s);
  ASSERT_EQ(s.pairs.size(), 1u);
  EXPECT_NEAR(s.pairs.fn[0] / (1e7 * R * U), 1.0, 1e-3);
  const double u_now = 2 * R - (s.x[1] - s.x[0]);
  step(stiff, s);
  EXPECT_NEAR(s.pairs.fn[0] / (2e7 * R * u_now), 1.0, 1e-3);
}

}  // namespace
}  // namespace dem
