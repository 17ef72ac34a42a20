// analysis_shear.h: geometry of the shear zones behind the wall (paper, section 3, Figs. 3-6):
// the main curved zone from the wall bottom to the free surface (inclination to the horizontal,
// thickness t_s) and the radial zone from the wall top (inclination to the vertical).
//
// Criterion (paper): "shear localization takes place if |omega| > 5 deg". Applied to the window
// field omega^c (analysis_grid.h, rotation_grid); windows with counts == 0 are outside the body
// and never in shear.
//
// Curved zone: tracked column by column (columns of window centres, moving away from the wall).
// In each column the runs of consecutive windows with |omega^c| > threshold are candidates; the
// centreline point of a run is its centroid weighted by (|omega^c| - threshold). The first point
// is the run nearest the wall bottom in the first column holding a run; each next point is the
// run nearest the straight-line prediction from the last (up to 5) points, accepted within a gate.
// Tracking ends when the run reaches the top valid window of its column (the free surface) or
// after `max_misses` columns without an acceptable run. Its inclination is given three ways
// (chord first-last point, least-squares line, mean of the segment angles). Its thickness is
// measured perpendicular to the centreline: at each centreline point of the middle part (by arc
// length, default 25 %..75 %), |omega^c| is sampled bilinearly along the local normal (tangent
// from a line fit through the 5 nearest points) out to the first threshold crossings on both
// sides (linear interpolation between samples); the thickness is the mean (and median) of those
// widths. Runs cut by the bottom or the top of the body (near the wall bottom and the free
// surface) have centroids pulled inwards, so the inclinations use the unclipped points only.
//
// Radial zone: rays from the wall top into the body at angles psi to the vertical, psi in
// [psi_min, psi_max] in steps of 0.5 deg; for each ray, the length of the contiguous run of
// |omega^c| > threshold that starts within one window of the wall top. The zone's inclination is
// the mean psi of the rays whose run is >= 95 % of the longest (the middle of the plateau that
// a band of finite thickness produces); found if the longest run >= min_radial_length.
#pragma once
#include <cstdint>
#include <vector>

#include "core/analysis_grid.h"
#include "core/frame.h"

namespace dem {

struct ShearZoneParams {
  double wall_x = 0;          // x of the wall face [m]
  double side = +1;           // +1: the body lies at x > wall_x; -1: at x < wall_x
  double bottom_y = 0;        // y of the wall bottom [m]
  double wall_top_y = 0.2;    // y of the wall top (paper: h = 0.2 m) [m]
  double threshold_deg = 5;   // |omega| above which a grain/window is in shear [deg] (paper: 5)
  double gate = 0;            // max |y - y_predicted| of the next centreline point [m];
                              // 0: max(window_y, 3 spacing_y)
  int max_misses = 3;         // columns without an acceptable run before tracking stops
  double middle_from = 0.25;  // arc-length fraction where the thickness average starts [-]
  double middle_to = 0.75;    // ... and ends [-]
  double psi_min_deg = 5;     // radial ray angles to the vertical scanned [deg]
  double psi_max_deg = 85;
  double min_radial_length = 0;  // [m]; 0: 3 window sizes
};

struct CurvedZone {
  bool found = false;            // >= 3 centreline points
  bool reaches_surface = false;  // the last run touched the top of the body
  std::vector<double> x, y;      // centreline points, from the wall bottom outwards [m]
  std::vector<uint8_t> clipped;  // 1 where the point's run touches the bottom or top of the
                                 // body (its centroid is biased); such points are left out of
                                 // the inclinations when >= 3 others remain
  double chord_inclination_deg = 0;  // angle of the chord first-last point to the horizontal
  double fit_inclination_deg = 0;    // angle of the least-squares line y(s)
  double mean_local_inclination_deg = 0;  // mean of the angles of consecutive segments
  double thickness = 0;          // mean perpendicular width of |omega^c| > threshold [m]
  double thickness_median = 0;   // median of the same samples [m]
  int thickness_samples = 0;     // centreline points that gave a width
};

struct RadialZone {
  bool found = false;
  double inclination_to_vertical_deg = 0;  // [deg]
  double length = 0;     // longest contiguous run along a ray from the wall top [m]
  double thickness = 0;  // perpendicular width at the middle of the run [m] (0 if not measured)
};

struct ShearZones {
  CurvedZone curved;
  RadialZone radial;
};

// Number of grains with |omega_deg| > threshold_deg (the paper's grains "in shear").
int count_in_shear(const Frame& f, double threshold_deg = 5);

// |omega^c| at (x, y) by bilinear interpolation of |values| (windows with counts == 0 read 0);
// 0 outside the grid's node range.
double sample_abs(const Grid& g, double x, double y);

CurvedZone find_curved_zone(const Grid& omega_c, const ShearZoneParams& p);
RadialZone find_radial_zone(const Grid& omega_c, const ShearZoneParams& p);
ShearZones find_shear_zones(const Grid& omega_c, const ShearZoneParams& p);

}  // namespace dem
