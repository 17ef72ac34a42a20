// scene_earth_pressure.h: the seed paper's experiment (section 3): a sand body 0.4 m x 0.2 m,
// one grain layer, behind a very rough vertical wall of height h that translates horizontally
// into the backfill (passive) or away from it (active).
//
// Geometry (x right, y up, the layer in the x-y plane, centres at z = 0):
//   wall 0 "bottom"  plane y = 0, normal +y
//   wall 1 "wall"    plane x = 0, normal +x, unbounded (moves); its rough grains reach h
//   wall 2 "far"     plane x = length, normal -x, frictionless, fixed
// Boundary "rough_grains" (default) adds a row of fixed grains of diameter d50 on the bottom and
// a column on the wall (riding with it); "no_slip" and "frictional" use the planes alone.
// With side_walls_depth D > 0 the free grains are spheres free in 3D between two smooth planes
//   wall 3 "front"   plane z = -D/2, normal +z, frictionless
//   wall 4 "back"    plane z = +D/2, normal -z, frictionless
// (the general 3D step); with D = 0 (default) their centres stay in the plane z = 0.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/model.h"
#include "core/state.h"

namespace dem {

enum class Boundary { kRoughGrains, kNoSlip, kFrictional };

struct EarthPressureParams {
  double d50 = 0.005;             // mean diameter [m]; diameters uniform in [0.5, 1.5] d50
  std::size_t count = 2600;       // grains
  double length = 0.4;            // body length [m]
  double height = 0.2;            // wall height h [m]
  double wall_velocity = 0.05;    // [m/s]
  bool passive = true;            // wall moves into the backfill (+x)
  double u_over_h_end = 0.15;     // end of the push [-]
  uint64_t seed = 1;
  Boundary boundary = Boundary::kRoughGrains;
  double wall_friction_deg = 18;  // planes' friction (kFrictional) [deg]
  double settle_friction_deg = 9; // friction while settling [deg]
  double settle_damping = 0.3;    // Cundall damping while settling [-]
  // area fraction of the generated grains' random sequential addition (RSA) [-]: the box they
  // are generated in is as tall as that fraction needs; RSA of discs jams near 0.55
  double generation_area_fraction = 0.40;
  double wall_grain_clearance = 0.1;  // gap between the bottom row and the wall's lowest grain [d50]
  double bottom_grain_diameter = 0.5; // diameter of the bottom row's fixed grains [d50]
  double side_walls_depth = 0;    // 0: a planar layer; > 0: 3D grains between side walls this far
                                  // apart [m], 1.5-2 d50 (the rough grains cover that depth)
  Material material;
  Numerics numerics;
  // optional given grains (centres x, y and radii) instead of generated ones [m]; given_z (same
  // length, or empty: z = 0) is used only between side walls
  std::vector<double> given_x, given_y, given_z, given_r;
};

struct EarthPressureScene {
  Model settle;                   // settling: reduced friction, no rolling, wall fixed
  Model push;                     // the paper's contact law, wall moving
  State state;
  int bottom = 0, wall = 1, far = 2;  // wall indices
  double h = 0.2, d50 = 0.005;
  double layer_depth = 0.005;     // depth of the one-grain layer for void ratios [m] (= d50)
  double x_inner = 0;             // x of the wall's inner face (rough grains included) at u = 0 [m]
  double y_inner = 0;             // y of the bottom's inner face [m]
  std::vector<uint32_t> free_grains;  // indices of grains that are not boundary grains
};

// Builds both models and the initial state (grains generated at random above the bottom, or the
// given ones). Returns "" or an error.
std::string build_earth_pressure(const EarthPressureParams& p, EarthPressureScene* scene);

// Body geometry and density of the free grains: surface height (mean top of the highest grain
// in columns 2 d50 wide), void ratios of the body rectangle [x_inner+u, length] x [y_inner, top]
// from volumes (layer depth d50) and from areas (2D). Grains are counted whole (summary only;
// the exact windowed void ratio is in analysis_grid.h).
struct BodyMeasure { double top, e3d, e2d, area; };
BodyMeasure measure_body(const EarthPressureScene& sc, const Model& m, const State& s);

}  // namespace dem
