// analysis_zones.h: shear zones wherever they form, as ridges of the omega^c window field
// (analysis_grid.h, rotation_grid), with no assumption on where a zone starts (the scans of
// analysis_shear.h start from the wall foot and the wall top). Pure functions of a Grid; no
// threads of their own.
//
// Method (a ridge detector after Steger 1998, "An unbiased detector of curvilinear structures",
// IEEE PAMI 20(2), on a field smoothed at the band's scale):
//   1. The field is smoothed by a Gaussian of standard deviation `smooth` (normalised over the
//      windows that hold grains, so the body's edges do not pull it down).
//   2. For each sign sigma (+1 clockwise, -1 anticlockwise, as the paper counts rotations), a
//      node of f = sigma omega^c_smoothed is a ridge node where f >= ridge_level, the Hessian's
//      most negative eigenvalue lambda_1 < 0 exceeds the other in magnitude (a line, not a
//      blob), and the maximum of f across the ridge (along lambda_1's eigenvector n, at
//      t = -(grad f . n) / lambda_1) lies within half a grid spacing of the node: the ridge point
//      is node + t n, a local maximum across the band direction. Only nodes whose eight
//      neighbours hold grains, and where at least min_coverage (95%) of the smoothing kernel's
//      weight falls on windows with grains (about 1.65 smoothing lengths inside a straight edge
//      of the body), are tested: nearer the edge the smoothing sees one side of a band only and
//      moves its ridge.
//   3. Ridge points are linked into polylines: from the highest unused one, each step goes to the
//      nearest unused ridge point within link_radius that lies ahead (within max_turn_deg of the
//      current direction) and runs the same way (its own direction within max_turn_deg), first
//      one way, then the other. The ridge points beside a finished polyline (within 1.5 grid
//      spacings) are used up with it, so a ridge two nodes wide gives one polyline.
//   4. Polylines of the same sign whose ends lie within merge_gap of each other, facing each
//      other within 30 deg, are joined (noise breaks a band's ridge here and there).
//   5. A polyline is a zone when it is at least min_length long, the mean of sigma omega^c (the
//      unsmoothed field) along it is at least min_mean, and that mean stands min_significance
//      noise levels of a path mean above the field's median: (mean - sigma median) /
//      (noise sqrt(l_c / L)), noise = 1.4826 MAD of the field, both taken beyond one window of
//      the candidates, the polylines at least min_length long and half as high as a zone (where
//      a quarter of the body at least is left: the bands would raise it), l_c the window size
//      (the field's correlation length), L the zone's length, as in analysis_shear.h;
//      min_significance is 5 (on noise alone like the real 5 mm fields', sd 3 deg, the highest
//      in 100 fields was 4.3).
// Each zone's thickness comes from profiles of sigma omega^c (unsmoothed) across the polyline at
// every grid spacing of its middle part (10-90% of its length), combined by their median at each
// offset: `thickness_fwhm` is the width at half the profile's height over the field's median (the
// "width at half the ridge height"), `thickness` its width above threshold_deg (the paper's
// criterion, "shear localization takes place if |omega| > 5 deg", as analysis_shear.h measures
// t_s), 0 when the profile's peak is below it.
#pragma once
#include <vector>

#include "core/analysis_grid.h"

namespace dem {

struct RidgeZoneParams {
  double threshold_deg = 5;   // the paper's criterion for "in shear" [deg]
  int sign = 0;               // +1 clockwise zones only, -1 anticlockwise only, 0 both
  double smooth = 0;          // Gaussian standard deviation [m]; 0: half the window size
  double ridge_level = 0;     // least smoothed sigma omega^c of a ridge node [deg]; 0: threshold/2
  double link_radius = 0;     // [m]; 0: 2 grid spacings
  double max_turn_deg = 45;   // [deg]
  double merge_gap = 0;       // [m]; 0: one window size
  double min_length = 0;      // [m]; 0: 3 window sizes
  double min_mean = 0;        // least mean sigma omega^c along a zone [deg]; 0: threshold_deg
  double min_significance = 5;  // [-] (noise alone: at most 4.3 in 100 fields, see the tests)
  double profile_half_width = 0;  // reach of the thickness profiles on each side [m]; 0: 3 windows
  double min_coverage = 0.95;  // least share of the smoothing kernel on the body at a ridge node [-]
};

struct RidgeZone {
  int sign = 0;                 // sign of omega^c in the zone (+1 clockwise)
  std::vector<double> x, y;     // the ridge polyline, from its start to its end [m]
  double start_x = 0, start_y = 0;  // its lower end (by y; by x where both ends lie within one
  double end_x = 0, end_y = 0;      // grid spacing in y) and its upper end [m]
  double length = 0;            // along the polyline [m]
  double inclination_deg = 0;   // least-squares (principal axis) line through the points, to the
                                // horizontal, in (-90, 90]: > 0 rising towards +x [deg]
  double chord_inclination_deg = 0;  // of the chord start - end, in (-90, 90] [deg]
  double mean_deg = 0;          // mean omega^c (signed) at the ridge points [deg]
  double peak_deg = 0;          // largest sigma omega^c at the ridge points, times sigma [deg]
  double thickness_fwhm = 0;    // width at half the ridge height [m] (0: not measured)
  double thickness = 0;         // width above threshold_deg [m] (0: the peak is below it)
  double significance = 0;      // [-]
};

struct RidgeZones {
  std::vector<RidgeZone> zones;  // by significance, highest first
  double noise = 0;              // robust standard deviation of the field away from the zones [deg]
  double median = 0;             // of the field away from the zones [deg]
  int ridge_points = 0;          // ridge nodes found, both signs (before linking)
};

// The zones of an omega^c window field (values in deg; counts > 0 where the window holds grains).
RidgeZones find_ridge_zones(const Grid& omega_c, const RidgeZoneParams& p = {});

// The field smoothed by a Gaussian of standard deviation `sigma` [m] over the valid windows
// (counts > 0; a weighted mean, so the edges keep their level); invalid windows stay 0, with the
// counts of the input. *coverage (if given) gets, per window, the share of the kernel's weight
// that fell on valid windows (1 inside the body, about 0.5 on a straight edge, 0 outside).
Grid smooth_grid(const Grid& g, double sigma, std::vector<double>* coverage = nullptr);

}  // namespace dem
