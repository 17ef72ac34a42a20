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
  const EarthPressureParams p = small_body();
  EarthPressureScene sc;
  ASSERT_EQ(build_earth_pressure(p, &sc), "");
  EXPECT_TRUE(sc.push.planar);
  EXPECT_EQ(sc.push.walls.size(), 3u);
  for (uint32_t i : sc.free_grains) EXPECT_EQ(sc.state.z[i], 0.0);
  // the rough rows: first the bottom row of touching grains of diameter db on y = 0, then the
  // wall's column of d50 grains from clearance x d50 above the row up to h, all at z = 0
  const double db = p.bottom_grain_diameter * p.d50, rb = 0.5 * p.d50;
  const int nb = static_cast<int>(std::floor(p.length / db));
  const double y0 = db + p.wall_grain_clearance * p.d50 + rb;
  const int nw = static_cast<int>(std::floor((p.height - y0 + rb) / p.d50)) + 1;
  ASSERT_EQ(sc.push.attached_grains.size(), static_cast<std::size_t>(nb + nw));
  for (int k = 0; k < nb + nw; ++k) {
    const bool bottom = k < nb;
    EXPECT_EQ(sc.push.attached_wall[k], bottom ? 0 : 1) << k;
    EXPECT_DOUBLE_EQ(sc.push.radius[k], bottom ? 0.5 * db : rb) << k;
    EXPECT_DOUBLE_EQ(sc.state.x[k], bottom ? 0.5 * db + k * db : rb) << k;
    EXPECT_DOUBLE_EQ(sc.state.y[k], bottom ? 0.5 * db : y0 + (k - nb) * p.d50) << k;
    EXPECT_EQ(sc.state.z[k], 0.0) << k;
  }
}

// No generated grain starts overlapping a boundary grain, whatever the bottom grains' size.
TEST(EarthPressureScene, BoundaryGrainsLeaveTheFreeGrainsRoomBetweenSideWalls) {
  for (double dbf : {0.5, 1.0, 1.5}) {
    EarthPressureParams p = small_body();
    p.side_walls_depth = 1.5 * p.d50;
    p.bottom_grain_diameter = dbf;
    EarthPressureScene sc;
    ASSERT_EQ(build_earth_pressure(p, &sc), "") << dbf;
    const State& s = sc.state;
    for (uint32_t a : sc.push.attached_grains) {
      ASSERT_LE(std::abs(s.z[a]) + sc.push.radius[a], 0.5 * p.side_walls_depth * (1 + 1e-12)) << dbf;
      for (uint32_t i : sc.free_grains) {
        const double dx = s.x[i] - s.x[a], dy = s.y[i] - s.y[a], dz = s.z[i] - s.z[a];
        const double rs = sc.push.radius[i] + sc.push.radius[a];
        ASSERT_GE(dx * dx + dy * dy + dz * dz, rs * rs * (1 - 1e-12)) << "db " << dbf << ", grains " << a << ", " << i;
      }
    }
  }
  EarthPressureParams p = small_body();
  p.side_walls_depth = 1.5 * p.d50;
  p.bottom_grain_diameter = 1.8;
  EarthPressureScene sc;
  EXPECT_NE(build_earth_pressure(p, &sc).find("bottom_grain_diameter"), std::string::npos);
}

// Given grains keep their z between side walls; one outside the slab is refused, named.
TEST(EarthPressureScene, GivenGrainsKeepTheirDepthBetweenSideWalls) {
  EarthPressureParams p = small_body();
  p.side_walls_depth = 1.5 * p.d50;
  p.given_x = {0.03, 0.06};
  p.given_y = {0.02, 0.02};
  p.given_z = {-0.002, 0.0015};
  p.given_r = {0.004, 0.005};
  EarthPressureScene sc;
  ASSERT_EQ(build_earth_pressure(p, &sc), "");
  ASSERT_EQ(sc.free_grains.size(), 2u);
  EXPECT_EQ(sc.state.z[sc.free_grains[0]], -0.002);
  EXPECT_EQ(sc.state.z[sc.free_grains[1]], 0.0015);
  p.given_z[1] = 0.0029;  // overlaps a side wall by a little less than a tenth of its radius
  EXPECT_EQ(build_earth_pressure(p, &sc), "");
  p.given_z[1] = 0.004;  // by 0.3 of its radius
  std::string err = build_earth_pressure(p, &sc);
  EXPECT_NE(err.find("grain 1"), std::string::npos) << err;
  p.given_z.pop_back();  // one depth for two grains
  err = build_earth_pressure(p, &sc);
  EXPECT_NE(err.find("1 depths z for 2 grains"), std::string::npos) << err;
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

TEST(EarthPressureScene, SideWallsCloserThanTheLargestGrainOrWiderThanTheRoughGrainsAreRejected) {
  EarthPressureParams p = small_body();
  p.side_walls_depth = 1.2 * p.d50;
  EarthPressureScene sc;
  std::string err = build_earth_pressure(p, &sc);
  EXPECT_NE(err.find("1.5 d50"), std::string::npos) << err;
  p.side_walls_depth = 2.5 * p.d50;
  err = build_earth_pressure(p, &sc);
  EXPECT_NE(err.find("2 d50"), std::string::npos) << err;
}

}  // namespace
}  // namespace dem
