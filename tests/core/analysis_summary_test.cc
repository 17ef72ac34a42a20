// analysis_summary_test.cc: region counts and the summary on a small lattice.
#include "core/analysis_summary.h"

#include <gtest/gtest.h>

#include <cmath>

namespace dem {
namespace {

// 10 x 10 square lattice of touching grains (d = 2 mm), all 180 lattice contacts, 1 N each
Frame lattice() {
  Frame f;
  const double r = 1e-3;
  f.layer_depth = 2 * r;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) {
      f.id.push_back(j * 10 + i);
      f.x.push_back((2 * i + 1) * r);
      f.y.push_back((2 * j + 1) * r);
      f.r.push_back(r);
      f.vx.push_back(0);
      f.vy.push_back(0);
      f.omega_deg.push_back(i >= 5 ? 10.0 : 0.0);
      f.dx.push_back(0);
      f.dy.push_back(0);
    }
  auto contact = [&](int a, int b) {
    f.ci.push_back(a);
    f.cj.push_back(b);
    f.fn.push_back(1);
    const double ex = f.x[b] - f.x[a], ey = f.y[b] - f.y[a], d = std::hypot(ex, ey);
    f.fx.push_back(ex / d);
    f.fy.push_back(ey / d);
  };
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) {
      if (i + 1 < 10) contact(j * 10 + i, j * 10 + i + 1);
      if (j + 1 < 10) contact(j * 10 + i, (j + 1) * 10 + i);
    }
  return f;
}

TEST(AnalysisSummary, ContactsInRegion) {
  const Frame f = lattice();
  // contact points lie on cell edges x = 2k mm (horizontal contacts) / y = 2k mm (vertical)
  EXPECT_EQ(count_contacts_in(f, {0, 0, 0.02, 0.02}), 180);
  // left half [0, 10 mm): horizontal contacts at x = 2, 4, 6, 8 mm (4 x 10) + vertical ones of
  // columns 0..4 (5 x 9)
  EXPECT_EQ(count_contacts_in(f, {0, 0, 0.010, 0.02}), 40 + 45);
  EXPECT_EQ(count_grains_in(f, {0, 0, 0.010, 0.02}), 50);
}

TEST(AnalysisSummary, SummaryOfLattice) {
  const Frame f = lattice();
  SummaryParams p;
  p.d50 = 2e-3;
  p.bounds = {0, 0, 0.02, 0.02};
  p.region = {0, 0, 0.010, 0.02};
  const AnalysisSummary s = summarize(f, p);
  EXPECT_EQ(s.grains, 100);
  EXPECT_EQ(s.contacts, 180);
  EXPECT_DOUBLE_EQ(s.coordination, 3.6);
  EXPECT_EQ(s.contacts_in_region, 85);
  EXPECT_EQ(s.grains_in_shear, 50);
  EXPECT_NEAR(s.mean_void_ratio, 6 / 3.14159265358979323846 - 1, 1e-12);
  EXPECT_NEAR(s.max_abs_omega_c, 10.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.mean_fn, 1.0);
  EXPECT_EQ(s.strong_contacts, 0);
  EXPECT_EQ(s.vortices, 0);
}

}  // namespace
}  // namespace dem
