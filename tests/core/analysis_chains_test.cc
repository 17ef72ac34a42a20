// analysis_chains_test.cc: grain stresses and force chains on small closed-form scenes.
#include "core/analysis_chains.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace dem {
namespace {

constexpr double kPi = 3.14159265358979323846;

int add_grain(Frame& f, double x, double y, double r) {
  f.id.push_back(static_cast<uint32_t>(f.x.size()));
  f.x.push_back(x);
  f.y.push_back(y);
  f.r.push_back(r);
  f.vx.push_back(0);
  f.vy.push_back(0);
  f.omega_deg.push_back(0);
  f.dx.push_back(0);
  f.dy.push_back(0);
  return static_cast<int>(f.x.size()) - 1;
}

// contact i-j with normal compression fn and tangential force ft (on j, along +90 deg of n)
void add_contact(Frame& f, int i, int j, double fn, double ft = 0) {
  const double ex = f.x[j] - f.x[i], ey = f.y[j] - f.y[i], d = std::hypot(ex, ey);
  const double nx = ex / d, ny = ey / d;
  f.ci.push_back(i);
  f.cj.push_back(j);
  f.fn.push_back(fn);
  f.fx.push_back(fn * nx - ft * ny);  // compression pushes j away from i
  f.fy.push_back(fn * ny + ft * nx);
}

// a straight column of 7 grains under an axial load F along direction a
Frame column(double a_deg, double F) {
  Frame f;
  const double r = 1e-3, d = 2 * r - 1e-6;  // overlap 1 um
  const double ux = std::cos(a_deg * kPi / 180), uy = std::sin(a_deg * kPi / 180);
  for (int k = 0; k < 7; ++k) add_grain(f, k * d * ux, k * d * uy, r);
  for (int k = 0; k + 1 < 7; ++k) add_contact(f, k, k + 1, F);
  return f;
}

TEST(AnalysisChains, PairStressClosedForm) {
  // two grains pressed by F along x: sigma_xx = F (r - delta/2) / V, others 0; s1 along x
  Frame f;
  const double r = 1e-3, delta = 2e-6, F = 10;
  add_grain(f, 0, 0, r);
  add_grain(f, 2 * r - delta, 0, r);
  add_contact(f, 0, 1, F);
  const auto s = grain_stresses(f);
  const double V = 4.0 / 3.0 * kPi * r * r * r, expect = F * (r - delta / 2) / V;
  for (int g = 0; g < 2; ++g) {
    EXPECT_NEAR(s[g].sxx, expect, 1e-12 * expect);
    EXPECT_NEAR(s[g].syy, 0, 1e-12 * expect);
    EXPECT_NEAR(s[g].sxy, 0, 1e-12 * expect);
    EXPECT_NEAR(s[g].s1, expect, 1e-12 * expect);
    EXPECT_NEAR(s[g].angle_deg, 0, 1e-9);
    EXPECT_EQ(s[g].contacts, 1);
  }
  // 2D variant divides by the disc area
  const auto s2 = grain_stresses(f, true);
  EXPECT_NEAR(s2[0].sxx, F * (r - delta / 2) / (kPi * r * r), 1e-9);
}

TEST(AnalysisChains, ShearedContactPrincipalDirection) {
  // pure tangential force: principal axes at +-45 deg to the branch; s1 = -s2
  Frame f;
  const double r = 1e-3;
  add_grain(f, 0, 0, r);
  add_grain(f, 2 * r, 0, r);
  add_contact(f, 0, 1, 0, 5.0);
  const auto s = grain_stresses(f);
  EXPECT_NEAR(std::fabs(s[0].angle_deg), 45, 1e-9);
  EXPECT_NEAR(s[0].s1, -s[0].s2, 1e-9 * std::fabs(s[0].s1));
}

// Column under axial load: ends carry one contact (half the stress of the interior, below the
// mean 12/7 of the interior value), so exactly one chain: the 5 interior grains, in order.
TEST(AnalysisChains, AxialColumnIsOneChain) {
  for (double a : {90.0, 30.0, 0.0, -60.0}) {
    const Frame f = column(a, 50.0);
    const ForceChains c = find_force_chains(f);
    ASSERT_EQ(c.count, 1) << a;
    ASSERT_EQ(c.chains[0].size(), 5u);
    const bool fwd = c.chains[0].front() == 1;
    for (int k = 0; k < 5; ++k) EXPECT_EQ(c.chains[0][k], static_cast<uint32_t>(fwd ? 1 + k : 5 - k));
    EXPECT_DOUBLE_EQ(c.mean_length, 5.0);
    EXPECT_EQ(c.chain_of[0], -1);
    EXPECT_EQ(c.chain_of[3], 0);
  }
}

// A loaded column (100 N) inside a weakly (< 0.5 N), randomly loaded square lattice is still found, alone.
TEST(AnalysisChains, ColumnInsideWeakLattice) {
  Frame f;
  const double r = 1e-3, d = 2 * r;
  const int N = 9;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) add_grain(f, i * d, j * d, r);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      const int g = j * N + i;
      const bool col = i == 4;
      if (i + 1 < N) add_contact(f, g, g + 1, 0.5 * u(rng), 0.3 * (u(rng) - 0.5));
      if (j + 1 < N) add_contact(f, g, g + N, col ? 100.0 : 0.5 * u(rng), col ? 0 : 0.3 * (u(rng) - 0.5));
    }
  const ForceChains c = find_force_chains(f);
  ASSERT_EQ(c.count, 1);
  // here the end grains (one strong contact) are still far above the lattice's mean: all N
  EXPECT_EQ(c.chains[0].size(), static_cast<std::size_t>(N));
  for (uint32_t g : c.chains[0]) EXPECT_EQ(g % N, 4u);
}

// Checkerboard of major directions (x on even, y on odd sites) on a square lattice: every branch
// joins grains whose directions differ by 90 deg, so no link and no chain.
TEST(AnalysisChains, NonAlignedLoadGivesNone) {
  Frame f;
  const double r = 1e-3;
  const int N = 8;
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) add_grain(f, i * 2 * r, j * 2 * r, r);
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      if (i + 1 < N) add_contact(f, j * N + i, j * N + i + 1, 1);
      if (j + 1 < N) add_contact(f, j * N + i, (j + 1) * N + i, 1);
    }
  std::vector<GrainStress> s(f.size());
  for (int j = 0; j < N; ++j)
    for (int i = 0; i < N; ++i) {
      GrainStress& t = s[j * N + i];
      t.s1 = 1.0 + 0.01 * ((i * 7 + j * 3) % 5);  // all above a lower mean in places
      t.angle_deg = (i + j) % 2 ? 90 : 0;
    }
  const ForceChains c = find_force_chains(f, s);
  EXPECT_EQ(c.count, 0);
  for (int v : c.chain_of) EXPECT_EQ(v, -1);
  // purely tangential contact forces: principal directions at 45 deg to every branch; with a
  // tolerance below 45 deg nothing links
  Frame g = f;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t k = 0; k < g.ci.size(); ++k) {
    const double ft = u(rng);
    const double ex = g.x[g.cj[k]] - g.x[g.ci[k]], ey = g.y[g.cj[k]] - g.y[g.ci[k]];
    const double dd = std::hypot(ex, ey);
    g.fn[k] = 0;
    g.fx[k] = -ft * ey / dd;
    g.fy[k] = ft * ex / dd;
  }
  ChainParams p;
  p.alpha_deg = 40;
  EXPECT_EQ(find_force_chains(g, p).count, 0);
}

TEST(AnalysisChains, StrongContacts) {
  Frame f;
  f.fn = {1, 2, 3, 10};
  const StrongContacts s = strong_contacts(f);
  EXPECT_DOUBLE_EQ(s.mean_fn, 4.0);
  EXPECT_EQ(s.count, 1);
  EXPECT_EQ(s.strong[3], 1);
  EXPECT_EQ(s.strong[2], 0);
}

}  // namespace
}  // namespace dem
