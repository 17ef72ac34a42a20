// scene_earth_pressure_test.cc: the seed scene's builder (core/scene_earth_pressure.h), here its
// layer between side walls: 3D spheres confined by two smooth planes, rough rows across the
// depth.
#include "core/scene_earth_pressure.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/simulation.h"

namespace dem {
namespace {

EarthPressureParams small_body() {
  EarthPressureParams p;
  p.d50 = 0.01;
  p.count = 200;
  p.length = 0.15;
  p.height = 0.1;
  return p;
}

TEST(EarthPressureScene, PlanarLayerByDefault) {
  EarthPressureScene sc;
  ASSERT_EQ(build_earth_pressure(small_body(), &sc), "");
  EXPECT_TRUE(sc.push.planar);
  EXPECT_EQ(sc.push.walls.size(), 3u);
  for (uint32_t i : sc.free_grains) EXPECT_EQ(sc.state.z[i], 0.0);
}

TEST(EarthPressureScene, SideWallsGiveA3dLayerThatKeepsItsGrainsBetweenThem) {
  EarthPressureParams p = small_body();
  p.side_walls_depth = 1.5 * p.d50;
  EarthPressureScene sc;
  ASSERT_EQ(build_earth_pressure(p, &sc), "");
  EXPECT_FALSE(sc.push.planar);
  EXPECT_EQ(step_variant(sc.push).rfind("3d", 0), 0u) << step_variant(sc.push);
  ASSERT_EQ(sc.push.walls.size(), 5u);
  EXPECT_EQ(sc.push.walls[3].normal[2], 1.0);
  EXPECT_EQ(sc.push.walls[4].normal[2], -1.0);
  EXPECT_EQ(sc.push.walls[3].friction_deg, 0.0);
  const double half = 0.5 * p.side_walls_depth;
  // the rough bottom and wall reach across the depth: fixed grains against each side wall on
  // both, so that no free grain slips between a row and a side wall
  int bottom_side = 0, wall_side = 0;
  for (uint32_t i : sc.push.attached_grains) {
    const double r = sc.push.radius[i], z = sc.state.z[i];
    ASSERT_LE(std::abs(z) + r, half * (1 + 1e-12));
    if (std::abs(std::abs(z) + r - half) < 1e-12 * half) ++(sc.push.attached_wall[i] == 0 ? bottom_side : wall_side);
  }
  EXPECT_GT(bottom_side, 0);
  EXPECT_GT(wall_side, 0);
  // generated inside the slab, at spread depths (not all in one plane)
  double zmin = 1, zmax = -1;
  for (uint32_t i : sc.free_grains) {
    const double r = sc.push.radius[i], z = sc.state.z[i];
    ASSERT_LE(std::abs(z) + r, half * (1 + 1e-12)) << "grain " << i;
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
  }
  EXPECT_GT(zmax - zmin, 0.2 * p.d50);
  // settling under gravity, the grains thrown across the slab at 1 m/s (without the walls they
  // would leave it by 50 mm in the 0.05 s): the walls hold every grain in the slab, with an
  // overlap of at most 1% of its radius
  Model m = sc.settle;
  State& s = sc.state;
  for (uint32_t i : sc.free_grains) s.vz[i] = i % 2 ? 1.0 : -1.0;
  choose_time_step(m, s);
  while (s.time < 0.05) steps(m, s, 1000);
  for (uint32_t i : sc.free_grains) {
    const double r = m.radius[i];
    ASSERT_TRUE(std::isfinite(s.z[i]));
    EXPECT_LE(std::abs(s.z[i]) + r, half + 0.01 * r) << "grain " << i;
  }
  EXPECT_GT(kinetic_energy(m, s), 0.0);
}

TEST(EarthPressureScene, SideWallsCloserThanTheLargestGrainAreRejected) {
  EarthPressureParams p = small_body();
  p.side_walls_depth = 1.2 * p.d50;
  EarthPressureScene sc;
  const std::string err = build_earth_pressure(p, &sc);
  EXPECT_NE(err.find("1.5 d50"), std::string::npos) << err;
}

}  // namespace
}  // namespace dem
