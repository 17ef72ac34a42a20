// state.h: the mutable state of a DEM simulation (structure of arrays).
//
// Everything that changes during a run is here, preallocated so that a step never allocates
// (the contact lists grow only when the neighbour list is rebuilt, and keep their capacity).
#pragma once
#include <cstdint>
#include <vector>

namespace dem {

// Per-pair arrays of the Verlet list (grain-grain candidates within r_i + r_j + skin).
// Pairs are sorted by (i, j) with i < j; the contact history (shear spring, moment) travels with
// a pair across rebuilds and is reset when the grains separate.
struct PairList {
  std::vector<uint32_t> i, j;          // grain indices, i < j (P)
  // history: tangential spring force on j [N], stored in the tangent plane. In planar mode only
  // fs[0] is used, as the signed component along t = e_z x n (the layout of the history depends
  // on the step variant, which is fixed by the model for the whole run).
  std::vector<double> fs_x, fs_y, fs_z;
  std::vector<double> m_x, m_y, m_z;   // bending moment on j [N m] (planar: m_z only)
  std::vector<double> m_tw;            // twisting moment on j about n [N m] (twisting only)
  std::vector<double> n_x, n_y, n_z;   // contact normal at the previous step (3D only) [-]
  // per-step outputs: force on j (i gets the opposite) [N]; torques on i and j [N m], stored
  // for the crossing pairs of a threaded step only (sized when partitioned for several threads)
  std::vector<double> f_x, f_y, f_z, ti_x, ti_y, ti_z, tj_x, tj_y, tj_z;
  std::vector<double> fn;              // normal force magnitude, 0 when not touching [N]
  // constants of the pair, derived from the radii when the list is built (no division in the
  // step): normal stiffness K_n = E_c 2RaRb/(Ra+Rb) (eq. 3) [N/m], 1/min(Ra,Rb) [1/m], and the
  // radii Ra of i and Rb of j [m] (read in order by the layer's vectorised pass, not gathered)
  std::vector<double> kn, inv_rmin, ra, rb;
  // the pairs into each grain as j, in increasing pair index: in_k[in_off[g]..in_off[g+1]) (built
  // with the constants; the layer's step gathers each grain's sum through it)
  std::vector<uint32_t> in_off, in_k;
  double kn_E_c = 0;                   // the E_c [Pa] that kn was computed with
  uint64_t kn_model = 0;               // and the Model::id whose radii it used
  // The step's division into ranges for threads (partition_pairs, for part_threads threads; 0 =
  // not made for this list). Range t holds grains [part_grain[t], part_grain[t+1]) and the pairs
  // [part_pair[t], part_pair[t+1]) whose i it holds. A pair whose j lies in a later range is a
  // crossing pair: listed in cross[cross_off[t]..cross_off[t+1]), computed first and stored, and
  // collected by j's range from cross_in[cross_in_off[j]..cross_in_off[j+1]) (in pair order).
  int part_threads = 0;
  std::vector<uint32_t> part_grain, part_pair, cross_off, cross, cross_in_off, cross_in;
  // each thread's share of the work [-] and its busy time since the division [s] (the next
  // division follows the threads' speeds)
  std::vector<double> part_share, part_busy;
  // The vectorised pass of the layer and of the 3D step (the contact law of every pair, before
  // the threads meet) is divided apart from the grains: thread t computes the pairs [part_pass[t], part_pass[t+1]),
  // in shares that follow its own busy time in the pass. One division for both stages left
  // each unbalanced, in opposite directions (a thread waited at the barrier, the other at
  // the end of the step).
  std::vector<uint32_t> part_pass;
  std::vector<double> part_share_pass, part_busy_pass;
  int part_age = 0;  // steps since the division
  std::size_t size() const { return i.size(); }
};

// Grain-wall candidates (grain within r + skin of the wall), sorted by (grain, wall).
struct WallPairList {
  std::vector<uint32_t> g, w;
  std::vector<double> fs_x, fs_y, fs_z, m_x, m_y, m_z, m_tw, n_x, n_y, n_z;  // history, as above
  std::vector<double> f_x, f_y, f_z;   // force on the grain [N]
  std::vector<double> fn;              // normal force magnitude [N]
  std::vector<uint32_t> off;           // CSR by grain: pairs of g are off[g]..off[g+1]
  std::size_t size() const { return g.size(); }
};

struct State {
  double time = 0;                 // simulated time [s]
  int64_t step = 0;                // steps taken
  double dt = 0;                   // current time step [s]

  // grains (N)
  std::vector<double> x, y, z;     // position [m]
  std::vector<double> vx, vy, vz;  // velocity at t - dt/2 (leapfrog) [m/s]
  std::vector<double> wx, wy, wz;  // angular velocity at t - dt/2 [rad/s]
  std::vector<double> qw, qx, qy, qz;  // orientation quaternion [-] (3D mode only)
  std::vector<double> rot_z;       // accumulated rotation about +z, not wrapped [rad]
  std::vector<double> fx, fy, fz;  // resultant force of the last step, before damping [N]
  std::vector<double> tx, ty, tz;  // resultant torque of the last step, before damping [N m]

  // walls (W): displacement from the model's point and velocity (set by the loading programme)
  std::vector<double> wall_dx, wall_dy, wall_dz;  // [m]
  std::vector<double> wall_vx, wall_vy, wall_vz;  // [m/s]
  std::vector<double> wall_fx, wall_fy, wall_fz;  // force of the grains on the wall [N]

  PairList pairs;
  WallPairList wall_pairs;

  // neighbour-list bookkeeping
  std::vector<double> x_ref, y_ref, z_ref;  // positions at the last rebuild [m]
  std::vector<double> wall_ref;             // wall displacement along its normal at rebuild [m]
  double skin = 0;                          // skin in use [m]
  int64_t rebuilds = 0;
  double max_disp2 = 0;                     // max squared displacement since rebuild [m^2]

  // scratch of the one-thread 3D pass (core/pair_stages.h, spatial_pair_pass), sized by the
  // step's preparation: the grains' positions [m], velocities [m/s] and spins [rad/s] packed
  // grain by grain, and their force [N] and torque [N m] sums; rewritten every step, so nothing
  // of the state's meaning lives here
  std::vector<double> pass_state, pass_sums;

  // diagnostics of the last step
  double max_overlap_ratio = 0;   // max U / min(Ra, Rb) [-]
  int64_t contacts = 0;           // grain-grain pairs touching

  std::size_t size() const { return x.size(); }
};

// Sizes the state for the model (zero velocities, identity orientation); positions must then
// be filled in by the scene.
void init_state(const struct Model& m, State& s);

}  // namespace dem
