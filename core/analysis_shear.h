// analysis_shear.h: geometry of the shear zones behind the wall (paper, section 3, Figs. 3-6):
// the main curved zone from the wall bottom to the free surface (inclination to the horizontal,
// thickness t_s) and the radial zone from the wall top (inclination to the vertical).
//
// Criterion (paper): "shear localization takes place if |omega| > 5 deg". Applied to the window
// field omega^c (analysis_grid.h, rotation_grid); windows with counts == 0 are outside the body
// and never in shear.
//
// Method: a scan of candidate paths, each scored by the mean of the signed field along it.
// A shear zone is a band whose grains rotate one way, so a path is scored on sigma * omega^c with
// one sign sigma per path (curved zone: from the wall's motion, curved_sense; radial zone: both
// signs tried unless radial_sign fixes it): noise of
// either sign averages out along a path, and a band of the other sense (the radial zone against
// the curved one, in the runs we have) does not add to the score.
//
// Curved zone: paths from the wall foot (wall_x, bottom_y) into the body with a direction angle
// to the horizontal that changes linearly with arc length, theta(l) = theta0 + kappa l (circular
// arcs; kappa = 0 gives the straight rays). theta0 in [theta_min, theta_max], kappa h in
// [kappa_min_h, kappa_max_h] (h: body height), and theta(l) must stay within [5, 89] deg so the
// path rises all the way. A path ends where it leaves the body (first invalid sample). Samples
// are left out of the score near the bottom (y < bottom_y + bottom_exclusion: the bottom row of
// fixed grains shears a thin layer), near the wall (distance < wall_exclusion) and near the wall
// top (distance < top_exclusion: the radial zone starts there), and within one window at most
// of the line of the radial zone (found first by a scan without the curved zone). The best path
// maximises the mean; a curved one is kept only if its mean beats the best straight ray's by
// curved_gain standard deviations of a path mean (else the freedom fits noise);
// theta0 is refined by the centroid of the peak of the scores over theta0 (at the best kappa).
//
// Quality: the path's contrast (mean minus the field's median) over the noise expected of a mean
// along that length, significance = contrast / (noise sqrt(l_c / L)), with noise the robust
// standard deviation (1.4826 MAD) of the field and l_c the window size (the field's correlation
// length). found needs significance >= min_significance and mean >= min_score.
//
// Thickness: profiles of sigma omega^c across the path (along the local normal) at each grid
// spacing of the middle part of the scored length (middle_from..middle_to), centred on a
// quadratic fitted to their peak offsets and combined by their median at each offset (robust to
// another zone crossing a few of them). thickness = width of that profile above the threshold (linearly interpolated crossings on both sides of its peak
// next to the path); 0 if the peak is below the threshold. thickness_fwhm = its width at half the
// height of the peak over the profile's far-field level. thickness_median = median of the same
// threshold width measured on each station's own profile.
//
// Radial zone: rays from the wall top (at min(wall_top_y, top of the body at the wall)) at angles
// psi to the vertical, psi in [psi_min, psi_max] by 0.5 deg, scored the same way up to where they
// come within half the curved zone's thickness (at least half a window) of the curved path, or
// leave the body. Same refinement (over psi), significance and profile thickness.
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
  int curved_sense = +1;      // sense of rotation in the curved zone: +1 passive (the wedge rises
                              // along the zone: clockwise, omega^c > 0, for side = +1; mirrored
                              // for side = -1), -1 active, 0 either (the more significant kept)
  int radial_sign = 0;        // sign of omega^c in the radial zone: +1, -1, 0 either
  double theta_min_deg = 10;  // start angles theta0 of the curved paths to the horizontal [deg]
  double theta_max_deg = 70;  // also the largest angle anywhere on a path
  double theta_step_deg = 0.5;
  double kappa_min_h = -1;    // curvature of the paths times the body height [-]
  double kappa_max_h = 2;     // (> 0: steepening away from the wall, as a log spiral)
  double kappa_step_h = 0.25;
  double curved_gain = 1;     // a curved path replaces the best straight ray only if its mean is
                              // higher by this many standard deviations of a path mean [-]
  double bottom_exclusion = 0;  // [m]; 0: window_y
  double wall_exclusion = 0;    // [m]; 0: window_x
  double top_exclusion = 0;     // [m]; 0: 2 window_x
  double middle_from = 0.25;  // scored-length fraction where the thickness average starts [-]
  double middle_to = 0.75;    // ... and ends [-]
  double min_significance = 4;  // [-] (noise alone: about 2.5-3.5 at most, see the tests)
  double min_score = 0;       // least mean of sigma omega^c along the zone [deg]; 0: threshold/2
  double psi_min_deg = 5;     // radial ray angles to the vertical scanned [deg]
  double psi_max_deg = 85;
  double min_radial_length = 0;  // least scored length of a radial ray [m]; 0: 3 window sizes
};

struct CurvedZone {
  bool found = false;            // significance >= min_significance and score >= min_score
  bool reaches_surface = false;  // the best path leaves the body through its top
  std::vector<double> x, y;      // centreline (the best path), from the wall foot outwards,
                                 // one point per grid spacing [m]
  std::vector<uint8_t> clipped;  // 1 where the point was left out of the score (bottom strip,
                                 // near the wall or the wall top, outside the body)
  std::vector<double> ridge_x, ridge_y;  // per scored point: the maximum of sigma omega^c across
                                         // the path within one window of it (for figures)
  double chord_inclination_deg = 0;  // angle of the chord wall foot - end of the path
  double fit_inclination_deg = 0;    // least-squares line through the path's points (foot to
                                     // end): the mean inclination (reported as "inclination_deg")
  double mean_local_inclination_deg = 0;  // mean tangent angle over the path's points
  double ray_inclination_deg = 0;    // best straight ray from the wall foot (kappa = 0 only)
  double start_inclination_deg = 0;  // theta0 of the best path
  double curvature = 0;              // kappa of the best path [1/m]
  int sign = 0;                      // sign of omega^c in the zone
  double score = 0;                  // mean of sign * omega^c over the scored points [deg]
  double fraction_in_shear = 0;      // of the scored points with sign * omega^c > threshold
  double significance = 0;           // (score - median) / (noise sqrt(l_c / L)) [-]
  double noise = 0;                  // robust standard deviation of the field [deg]
  double scored_length = 0;          // L [m]
  double thickness = 0;          // width of the median profile above the threshold [m]
  double thickness_median = 0;   // median of the per-station widths above the threshold [m]
  int thickness_samples = 0;     // stations that gave a width
  double thickness_fwhm = 0;     // width of the median profile at half its height [m]
  double profile_peak = 0;       // peak of the median profile [deg]
};

struct RadialZone {
  bool found = false;
  double inclination_to_vertical_deg = 0;  // [deg]
  double length = 0;     // scored length of the best ray (wall top to the curved zone) [m]
  double thickness = 0;  // width of the median profile above the threshold [m] (0 if below)
  double thickness_fwhm = 0;  // [m]
  int sign = 0;
  double score = 0;          // [deg]
  double significance = 0;   // [-]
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

// omega^c at (x, y) by bilinear interpolation; false (and v untouched) unless the four nodes
// around it lie in the grid and have counts > 0.
bool sample_valid(const Grid& g, double x, double y, double& v);

// Median of v (the mean of the two middle values for an even count); 0 for none.
double median_of(std::vector<double> v);

// Width of the part of profile P (offsets d0 + k dd [m]) around its peak near 0 (|d| <= near)
// that lies above `level`; crossings interpolated linearly; the profile's ends (or undefined
// values, NaN) count as crossings. -1 when the peak is not above the level; *peak_out (if given)
// gets the peak.
double width_above(const std::vector<double>& P, double d0, double dd, double near, double level,
                   double* peak_out = nullptr);

CurvedZone find_curved_zone(const Grid& omega_c, const ShearZoneParams& p);
// The radial scan stops at `curved` when it was found (pass a default CurvedZone for none).
RadialZone find_radial_zone(const Grid& omega_c, const ShearZoneParams& p,
                            const CurvedZone& curved);
RadialZone find_radial_zone(const Grid& omega_c, const ShearZoneParams& p);
ShearZones find_shear_zones(const Grid& omega_c, const ShearZoneParams& p);

}  // namespace dem
