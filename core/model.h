// model.h: the immutable description of a DEM simulation.
//
// Design (after MuJoCo's mjModel / mjData split): everything that does not change while the
// simulation runs lives here and is passed as `const Model&`; everything that changes lives in
// `State` (state.h). A scene builder fills a `Model`, calls `finalize_model()` once, and from then
// on the model is read-only. Per-particle arrays are structure-of-arrays, indexed 0..N-1.
// Units are SI throughout: m, kg, s, N, N*m, Pa, rad.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/contact_law.h"

namespace dem {

// Degrees of freedom a particle may have blocked (bit set = blocked, as YADE's blockedDOFs).
enum Dof : uint8_t {
  kDofX = 1, kDofY = 2, kDofZ = 4,     // translations
  kDofRX = 8, kDofRY = 16, kDofRZ = 32, // rotations
  kDofAll = 63,
  // The paper's one-grain layer: grains move in x-y and rotate about z only.
  kDofPlanar = kDofZ | kDofRX | kDofRY,
};

// Contact material: the five local parameters of the paper (section 2) plus density.
struct Material {
  double E_c = 0.3e9;            // contact modulus E_c [Pa]; K_n = E_c 2RaRb/(Ra+Rb) (eq. 3)
  double nu_c = 0.3;             // stiffness ratio v_c [-]; K_s = v_c K_n (eq. 3)
  double friction_deg = 18.0;    // inter-particle friction angle mu [deg] (eq. 4)
  double beta = 0.7;             // rolling stiffness coefficient [-]; K_r = beta K_s Ra Rb (eq. 5)
  double eta = 0.4;              // rolling limit coefficient [-] (eq. 6)
  double density = 2600.0;       // grain density rho [kg/m^3] (paper: unit weight 25.5 kN/m^3)
};

// Which radius multiplies eta |F_n| in the rolling cap (eq. 6).
enum class RollingLimitRadius { kMean, kMin };  // paper: (Ra+Rb)/2; YADE's code: min(Ra,Rb)

// Tangential behaviour of a wall's surface.
enum class WallSurface {
  kFrictional,  // Mohr-Coulomb cap with the wall's own friction angle
  kNoSlip,      // the tangential spring is never capped (no relative slip)
};

// A rigid plane wall. The plane passes through `point` with unit `normal` pointing into the
// granular domain; particles on the positive side are in contact when closer than their radius.
// A wall acts on a grain as a grain of the same radius would (YADE's convention for box walls):
// K_n = E_c R, K_s = v_c E_c R, K_r = beta K_s R^2, rolling cap eta R |F_n|.
struct Wall {
  std::string name;
  double point[3] = {0, 0, 0};   // a point on the plane at t = 0 [m]
  double normal[3] = {0, 1, 0};  // unit normal into the domain [-]
  WallSurface surface = WallSurface::kFrictional;
  double friction_deg = 18.0;    // wall friction angle [deg] (kFrictional only)
  // Optional finite extent: the contact exists only when the grain centre's coordinate along
  // axis `extent_axis` (0,1,2) lies in [extent_lo, extent_hi] (measured in the wall's frame,
  // i.e. relative to its current displacement). extent_axis = -1: infinite plane.
  int extent_axis = -1;
  double extent_lo = 0, extent_hi = 0;  // [m]
};

// Numerical settings.
struct Numerics {
  double dt = 0;                 // time step [s]; 0 = safety * stable estimate (timestep.h)
  double dt_safety = 0.5;        // safety factor on the stable estimate [-], (0, 1]
  double damping = 0.08;         // Cundall local damping alpha [-], [0, 1) (eq. 7)
  // Normal viscous damping ratio zeta [-], [0, 1): a dashpot beside the normal spring of the
  // layer's planar law (core/contact_law.h, planar_contact_kn); 0 = the paper's law
  double contact_damping = 0;
  double skin = 0;               // Verlet skin [m]; 0 = 0.3 * mean radius (push, element tests 0.1)
  // Inertial density scaling [-], >= 1: the grains' mass and moment of inertia in Newton's law
  // are multiplied by it while their weight is not, so the stable time step grows by its square
  // root and quasi-static results are unchanged as long as the inertial number stays small
  // (Thornton 2000, Geotechnique 50(1); O'Sullivan 2011, "Particulate DEM", sec. 3.9).
  double mass_scaling = 1;
  int threads = 1;               // worker threads for this simulation (>= 1)
  RollingLimitRadius rolling_limit_radius = RollingLimitRadius::kMean;
  // form of the contact moment law (core/contact_law.h): incremental with an irreversible cap
  // (eqs. 5-6, the default), elastic without a cap, or total (capped, reversible)
  RollingLaw rolling_law = RollingLaw::kIncremental;
  bool rolling = true;           // contact moments (eqs. 5-6); false = pure spheres
  bool twisting = false;         // twisting moment about the normal (off in the paper)
  // 3D: integrate the grains' orientations (State::qw..qz, q <- exp(w dt / 2) q each step). They
  // act on nothing (the grains are spheres) and are path dependent: false leaves them as they
  // are, for a run whose outputs never read them (the jobs: api/scene_params.cc)
  bool orientations = true;
  int guard_interval = 100;      // steps between stability-guard scans (stability.h)
  double max_overlap_ratio = 0.5;  // guard: overlap / min radius above which the run is unstable
};

struct Model {
  // particles (N)
  std::vector<double> radius;        // radius R [m] (N)
  std::vector<double> mass;          // mass m [kg] (N)
  std::vector<double> inertia;       // moment of inertia 2/5 m R^2 [kg m^2] (N)
  // blocked DOF bits, Dof (N); 4 bytes a grain, as attached_wall: the vectorised integration
  // loops (grain_stages.h) take their width from their narrowest array, and one byte made GCC
  // run 64 grains an iteration, leaving up to 63 to a scalar remainder with branches
  std::vector<int32_t> blocked;
  std::vector<int32_t> attached_wall;  // wall index the grain moves with rigidly, or -1 (N)

  Material material;
  std::vector<Wall> walls;
  double gravity[3] = {0, -9.81, 0};  // gravitational acceleration [m/s^2]
  Numerics numerics;

  // domain: grains must stay inside this box; it also bounds the neighbour grid [m]
  double domain_lo[3] = {0, 0, 0}, domain_hi[3] = {0, 0, 0};

  // derived by finalize_model(); read-only afterwards
  uint64_t id = 0;                   // unique per finalize_model() call (copies share it)
  bool planar = false;               // every free grain has kDofPlanar blocked and walls are in-plane
  double tan_mu = 0;                 // tan(friction) grains [-]
  std::vector<double> wall_tan_mu;   // tan(friction) per wall [-]; +inf for kNoSlip
  bool walls_frictionless = false;   // every wall_tan_mu is 0 (the 3D wall pass skips eq. 2)
  double r_min = 0, r_max = 0, r_mean = 0;  // [m]
  // inverse inertial mass and moment of inertia, 1/(mass_scaling m) and 1/(mass_scaling I)
  std::vector<double> inv_mass, inv_inertia;  // [1/kg], [1/(kg m^2)]; 0 for attached grains
  std::vector<uint32_t> attached_grains;     // indices of grains riding on a wall

  std::size_t size() const { return radius.size(); }
};

// Appends one sphere of radius r with mass from the material density; returns its index.
int add_sphere(Model& m, double r, uint8_t blocked = 0, int attached_wall = -1);

// Checks the model and fills its derived fields; returns an empty string or an error message.
std::string finalize_model(Model& m);

}  // namespace dem
