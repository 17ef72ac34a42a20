// element_test.h: what the element tests (the triaxial and biaxial scenes,
// scene_element_test_driver.cc) share: the stress servo of a rigid wall, the stresses of a
// wall-bounded cell, the strength and dilatancy formulas, and the summary's element_test block.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/model.h"
#include "core/state.h"

namespace api {

// A cuboid cell of rigid plane walls, 2a the low and 2a+1 the high wall of axis a (x, y, and z
// in 3D; `axes` = 2 for a layer, whose extent along z is `depth`), each with its normal along its
// axis into the cell. Its extents and face areas follow the walls' current positions (their
// displacements in the state), and a wall's stress is the grains' force on it along its normal
// over its current face area (as YADE's TriaxialStressController, from the other walls'
// positions).
struct WallCell {
  const dem::Model* m = nullptr;
  int axes = 3;
  double depth = 0;  // the layer's extent along z (axes = 2) [m]

  double pos(const dem::State& s, int w) const;  // wall w's position along its axis [m]
  double len(const dem::State& s, int a) const;  // the extent along axis a [m]
  double volume(const dem::State& s) const { return len(s, 0) * len(s, 1) * len(s, 2); }
  double area(const dem::State& s, int a) const { return volume(s) / len(s, a); }  // [m^2]
  double sigma(const dem::State& s, int w) const;  // wall w's normal stress [Pa], compression +
  double sigma_axis(const dem::State& s, int a) const {  // the mean of its two walls [Pa]
    return 0.5 * (sigma(s, 2 * a) + sigma(s, 2 * a + 1));
  }
  // the summed normal stiffness K_n = E_c R of each wall's touching contacts [N/m] (model.h: a
  // wall acts on a grain as a grain of the same radius)
  void stiffness(const dem::State& s, std::vector<double>& k) const;
};

// The servo of one rigid wall (after YADE's TriaxialStressController and Thornton 2000,
// Geotechnique 50(1), sec. 3): the wall's speed into the sample is proportional to the stress
// error, v = g (sigma_target - sigma_measured), with the gain g = alpha A / (K_w dt): in one
// step the wall then closes the fraction alpha of the force error as if the grains in contact
// with it did not move (K_w = the sum of the normal stiffnesses of its contacts, A its area).
// The grains do yield, so the assembly's stiffness is below K_w and the correction never
// overshoots for alpha <= 1. The speed is capped at |v| <= v_max; a wall without contact
// (K_w = 0) moves into the sample at v_max. Returns the speed into the sample [m/s].
double servo_speed(double sigma, double target, double area, double k_wall, double dt,
                   double alpha, double v_max);

// The integral part of a servo in the shear (with servo_speed's, a PI controller: a
// proportional servo alone lags a wall that must keep moving, by the error its speed needs):
// the wall moves at bias + v_p, capped at |v| <= v_max, and the bias gathers v_p / n each step
// while the speed is below its cap (no wind-up), i.e. an integral time of n steps; n <= 0: no
// integral part (a PI controller with conditional integration against wind-up, e.g. Astrom &
// Murray, Feedback Systems, 2008, sec. 10.4). Returns the speed into the sample [m/s].
double servo_pi_speed(double v_p, double& bias, double v_max, double n);

// The mobilised friction angle [deg] from the major and minor principal stresses [Pa] (Mohr-
// Coulomb, no cohesion): sin phi = (sigma_1 - sigma_3) / (sigma_1 + sigma_3); 0 where the sum
// is not positive.
double friction_angle_deg(double sigma_1, double sigma_3);

// The dilatancy angle [deg] from the rate r = d eps_v / d eps_1 (compression positive):
// sin psi = -r / (2 - r), for the triaxial test (eps_2 = eps_3) and for plane strain (eps_2 = 0)
// alike (Vermeer & de Borst 1984, Heron 29(3), eqs. for psi; Schanz & Vermeer 1996,
// Geotechnique 46(1)). Positive psi: dilation.
double dilatancy_angle_deg(double r);

// Passive earth-pressure coefficients of a friction angle phi [deg]: Rankine's (smooth vertical
// wall, level backfill), K_p = (1 + sin phi) / (1 - sin phi); Coulomb's with wall friction
// delta [deg] (vertical wall, level backfill; e.g. Craig's Soil Mechanics, eq. for K_p):
// K_p = cos^2 phi / (cos delta (1 - sqrt(sin(phi + delta) sin phi / cos delta))^2).
double kp_rankine(double phi_deg);
double kp_coulomb(double phi_deg, double delta_deg);

// Watches a servo's relative stress error: error() says the servo cannot hold its stress once
// the error has stayed above `tol` over an axial-strain span longer than `span`.
class HoldMonitor {
 public:
  HoldMonitor(double tol, double span) : tol_(tol), span_(span) {}
  // the relative error |sigma - target| / target at axial strain eps; "" or the error
  std::string observe(double eps, double rel_error, const std::string& wall);
  double since() const { return since_; }
  void set_since(double s) { since_ = s; }

 private:
  double tol_, span_;
  double since_ = -1;  // the strain where the error rose above tol (-1: it is within)
};

// The element_test block of the summary from the series of the shear: axial strain eps_1 [-],
// volumetric strain eps_v [-] (compression positive), sigma_1 and the minor stress sigma_3
// [Pa] (a triaxial's: the mean of its two lateral stresses), each a column of equal length.
// phi_peak_deg at the row of largest phi; phi_residual_deg the mean over the last quarter of
// the axial strain reached; dilatancy_deg_at_peak from the least-squares slope of eps_v over
// eps_1 within +-`window` of the peak's strain; K_p_rankine and K_p_coulomb (delta = mu_deg)
// of both. e0, e_end: void ratios after compaction and at the end.
nlohmann::json element_summary(const std::vector<double>& eps_1, const std::vector<double>& eps_v,
                               const std::vector<double>& sigma_1,
                               const std::vector<double>& sigma_3, double window, double mu_deg,
                               double e0, double e_end);

}  // namespace api
