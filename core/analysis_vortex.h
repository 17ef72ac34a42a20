// analysis_vortex.h: displacement fluctuations and vortex structures (paper, section 3, Fig. 8:
// "displacement difference vector (V_i - V_avg) ... V_avg = (1/n) sum V_i"; vortices of diameter
// ~ t_s along the curved shear zone, rotating anticlockwise).
//
// Fluctuations: u_i = d_i - mean(d) over the grains given (the paper's definition), or, as an
// option, d_i minus a local affine fit d(x) = a + B (x - x_i) by least squares over the grains
// within a radius (the fit's value a at x_i is removed; falls back to the local mean when fewer
// than 3 non-collinear neighbours are found).
//
// Vortex detection (Graftieaux, Michard, Grosjean 2001, "Combining PIV, POD and vortex
// identification algorithms for the study of unsteady turbulent swirling flows", Meas. Sci.
// Technol. 12, 1422-1429). The fluctuations are interpolated onto a square grid by a normalised
// Gaussian kernel (sigma ~ d50, cut at 3 sigma); nodes with kernel weight sum < 0.3 are outside
// the body. At each node P, over the valid nodes M of the disc S of radius R around P,
//   Gamma1(P) = (1/N) sum (PM x u_M)_z / (|PM| |u_M|),
//   Gamma2(P) = (1/N) sum (PM x (u_M - u~_P))_z / (|PM| |u_M - u~_P|),  u~_P = mean of u over S.
// |Gamma2| > 2/pi marks a region where rotation dominates strain (a vortex core); its sign gives
// the sense (> 0 anticlockwise, x to the right and y up). Gamma1/Gamma2 are evaluated only at
// nodes whose whole disc S lies inside the body (a truncated disc biases Gamma2: half a disc of
// simple shear gives 0.68 > 2/pi), so a band of width R along the boundary is not searched. Nodes where the local rms of
// |u_M - u~_P| is below min_rel_magnitude times the rms of |u| over the grid are set to 0 (a field
// without motion has no vortices). Vortices are the 4-connected regions of Gamma2 > 2/pi and of
// Gamma2 < -2/pi whose area is >= min_area; each is reported with its centroid (weights
// |Gamma2| - 2/pi), equivalent diameter 2 sqrt(A/pi), sense, circulation (integral of the
// vorticity du_y/dx - du_x/dy over the region, central differences) and peak |Gamma1|.
#pragma once
#include <vector>

#include "core/analysis_grid.h"
#include "core/frame.h"

namespace dem {

enum class FluctuationMode {
  kGlobalMean,   // u_i = d_i - (1/n) sum d (the paper's definition)
  kLocalAffine,  // u_i = d_i - (a + B (x_i - x_i)) fitted over grains within `radius`
};

struct Fluctuations {
  std::vector<double> ux, uy;      // n [m]
  double mean_dx = 0, mean_dy = 0; // mean displacement over all grains [m]
};

// Fluctuations of the frame's displacements dx, dy. `radius` [m] is used by kLocalAffine only
// (e.g. 5 d50; must be > 0 then).
Fluctuations displacement_fluctuations(const Frame& f,
                                       FluctuationMode mode = FluctuationMode::kGlobalMean,
                                       double radius = 0);

struct VortexParams {
  Rect bounds;                  // region analysed [m]; empty (x1 <= x0): grain_bounds(frame)
  double d50 = 0;               // mean grain diameter [m] (> 0); sets the defaults below
  double spacing = 0;           // grid spacing [m]; 0: d50
  double sigma = 0;             // Gaussian kernel width [m]; 0: d50
  double radius = 0;            // Gamma neighbourhood radius R [m]; 0: 2.5 d50
  double threshold = 0.63661977236758134;  // |Gamma2| threshold, 2/pi (Graftieaux et al.)
  double min_area = 0;          // smallest vortex area [m^2]; 0: pi (1.5 d50)^2 (3 d50 across)
  double min_rel_magnitude = 0.05;  // local fluctuation floor relative to the grid's rms [-]
};

struct Vortex {
  double x = 0, y = 0;      // centre [m]
  double diameter = 0;      // equivalent diameter 2 sqrt(area / pi) [m]
  double area = 0;          // [m^2]
  int sense = 0;            // +1 anticlockwise (the paper's vortices), -1 clockwise
  double circulation = 0;   // integral of vorticity over the region [m^2] (per frame interval)
  double mean_vorticity = 0;  // circulation / area [-]
  double peak_gamma1 = 0;   // max |Gamma1| in the region [-]
  int nodes = 0;
};

struct VortexField {
  Grid ux, uy;          // interpolated fluctuations (counts: 1 valid, 0 outside the body)
  Grid vorticity;       // du_y/dx - du_x/dy [-]
  Grid gamma1, gamma2;  // Graftieaux criteria [-]
  std::vector<Vortex> vortices;
  int count(int sense) const {
    int c = 0;
    for (const Vortex& v : vortices) c += v.sense == sense;
    return c;
  }
};

// Vortices of the fluctuation field u (length n each) at the frame's grain centres.
VortexField find_vortices(const Frame& f, const std::vector<double>& ux,
                          const std::vector<double>& uy, const VortexParams& p);
// Convenience: global-mean fluctuations of the frame's displacements.
VortexField find_vortices(const Frame& f, const VortexParams& p);

}  // namespace dem
