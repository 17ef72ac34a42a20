// frame.h: a plain snapshot of a planar granular body, the input of the analyses (analysis_*.h)
// and of the result writers. Filled by the scene drivers between steps; no engine internals.
// All lengths in m, angles in degrees, forces in N. Arrays of grains have length n, arrays of
// contacts length nc.
#pragma once
#include <cstdint>
#include <vector>

namespace dem {

// The paper's rotation convention: omega positive clockwise in the x-y plane viewed with x to the
// right and y up (z towards the viewer), i.e. the negative of the rotation about +z.
inline double paper_rotation_deg(double rot_z_rad) {
  return -rot_z_rad * (180.0 / 3.14159265358979323846);
}

struct Frame {
  int index = 0;                 // frame number in the run, 0-based
  int64_t step = 0;              // engine step when taken
  double time = 0;               // simulated time [s]
  double u_over_h = 0;           // normalised wall displacement u/h [-]
  double layer_depth = 0;        // depth of the one-grain layer used for void ratios [m]

  // grains (n): free grains only (boundary grains fixed to walls are excluded)
  std::vector<uint32_t> id;      // stable grain id (index in the model)
  std::vector<double> x, y;      // centre [m]
  std::vector<double> z;         // centre's z [m] of a 3D model; empty for a planar one
  std::vector<double> r;         // radius [m]
  std::vector<double> vx, vy;    // velocity [m/s]
  std::vector<double> omega_deg; // accumulated rotation since the start of the wall's motion,
                                 // positive clockwise (paper's convention), not wrapped [deg]
  std::vector<double> dx, dy;    // displacement since the previous frame [m]

  // grain-grain contacts in force (nc); indices are positions in the grain arrays above
  std::vector<uint32_t> ci, cj;
  std::vector<double> fn;        // normal force magnitude [N]
  std::vector<double> fx, fy;    // total contact force on cj (ci gets the opposite) [N]

  std::size_t size() const { return x.size(); }
};

}  // namespace dem
