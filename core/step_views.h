// step_views.h: the arrays that the stages of a step (step_stages.h) read and write, as views of
// raw pointers into the Model and the State: the grains', the grain-grain pairs' and the walls'.
// A view is made once per step, after the lists are rebuilt (which may move the arrays), and
// read by every thread; the stages write through its pointers and never resize a container.
// A stage that loops takes its views by value: the compiler then keeps the arrays' addresses in
// registers, where through a reference it reloads them at every grain (a store through one of
// them might, for all it knows, change the view) and does not vectorise a loop whose base
// addresses are reloaded.
#pragma once
#include <cstdint>

#include "core/contact_law.h"
#include "core/model.h"
#include "core/state.h"

namespace dem {

// Per grain: the state's kinematics and sums, and the model's constants.
struct GrainArrays {
  double *__restrict x, *__restrict y, *__restrict z;         // position [m]
  double *__restrict vx, *__restrict vy, *__restrict vz;      // velocity [m/s]
  double *__restrict wx, *__restrict wy, *__restrict wz;      // angular velocity [1/s]
  double *__restrict fx, *__restrict fy, *__restrict fz;      // force [N]
  double *__restrict tx, *__restrict ty, *__restrict tz;      // torque [N m]
  double *__restrict qw, *__restrict qx, *__restrict qy, *__restrict qz;  // orientation (3D)
  double* __restrict rot_z;                                   // accumulated rotation about z
  const double *__restrict x_ref, *__restrict y_ref, *__restrict z_ref;  // at the list build
  const double *__restrict radius, *__restrict mass, *__restrict inv_mass, *__restrict inv_inertia;
  const int32_t* __restrict blocked;
  const int* __restrict attached_wall;          // the wall a grain rides on, or -1
  const uint32_t* __restrict attached;          // the grains riding on a wall, sorted
  std::size_t n_attached;
};

// The history and the outputs of a list of contacts, grain-grain (PairList) or grain-wall
// (WallPairList): the same arrays in both.
struct ContactArrays {
  double *__restrict fs_x, *__restrict fs_y, *__restrict fs_z;  // tangential spring [N]
  double *__restrict m_x, *__restrict m_y, *__restrict m_z;     // bending moment [N m]
  double* __restrict m_tw;                                      // twisting moment [N m]
  double *__restrict n_x, *__restrict n_y, *__restrict n_z;     // previous normal (3D)
  double* __restrict fn;                                        // normal force [N]
  double *__restrict f_x, *__restrict f_y, *__restrict f_z;     // force [N]

  // contact k has opened: no force, and its history is lost (no tension, eq. 1)
  void clear(std::size_t k) const {
    fs_x[k] = fs_y[k] = fs_z[k] = 0;
    m_x[k] = m_y[k] = m_z[k] = m_tw[k] = 0;
    n_x[k] = n_y[k] = n_z[k] = 0;
    f_x[k] = f_y[k] = f_z[k] = fn[k] = 0;
  }
};

// The grain-grain pairs (PairList): indices, constants, history and outputs (force on j and, where
// they are stored, the torques on i and j), and the step's division into ranges.
struct PairArrays : ContactArrays {
  const uint32_t *__restrict i, *__restrict j;
  const double *__restrict kn, *__restrict inv_rmin, *__restrict ra, *__restrict rb;
  double *__restrict ti_x, *__restrict ti_y, *__restrict ti_z;
  double *__restrict tj_x, *__restrict tj_y, *__restrict tj_z;
  const uint32_t *__restrict in_off, *__restrict in_k;  // the pairs into each grain as j
  const uint32_t *__restrict part_grain, *__restrict part_pair, *__restrict part_pass;
  const uint32_t *__restrict cross_off, *__restrict cross, *__restrict cross_in_off,
      *__restrict cross_in;
};

// The grain-wall contacts (WallPairList, force on the grain) with the walls they touch.
struct WallArrays : ContactArrays {
  const uint32_t *__restrict g, *__restrict w, *__restrict off;  // grain, wall, CSR by grain
  const Wall* walls;
  const double* __restrict tan_mu;                               // per wall
  bool frictionless;  // Model::walls_frictionless (the vectorised 3D wall pass then skips eq. 2)
  const double *__restrict dx, *__restrict dy, *__restrict dz;  // the walls' displacements [m]
  const double *__restrict vx, *__restrict vy, *__restrict vz;  // and velocities [m/s]
};

// The features a step is compiled for: the layer (planar) or 3D, rolling resistance (eqs. 5-6),
// damping (eq. 7), the vectorised branch-free loops (kVec) or the per-pair loops, and the form
// of the contact moment law (RollingLaw, core/contact_law.h; only read with kRolling).
template <bool kPlanar_, bool kRolling_, bool kDamping_, bool kVec_,
          RollingLaw kLaw_ = RollingLaw::kIncremental>
struct StepVariant {
  static constexpr bool kPlanar = kPlanar_, kRolling = kRolling_, kDamping = kDamping_,
                        kVec = kVec_;
  static constexpr RollingLaw kLaw = kLaw_;
};

// What a stage needs besides the arrays: the law's constants and the step's numbers.
struct StepParams {
  LawParams law;
  double dt;        // this step's time step [s]
  double alpha;     // Cundall damping (eq. 7) [-]
  double g[3];      // gravity [m/s^2]
  bool orientations;  // 3D: integrate the grains' orientations (Numerics::orientations)
};

// The scratch of the one-thread 3D pass (State::pass_state, pass_sums).
struct PassScratch {
  double *__restrict state, *__restrict sums;
};

// One step's views, made by thread 0 before the step (make_step_views).
struct StepViews {
  GrainArrays g;
  PairArrays p;
  WallArrays w;
  StepParams prm;
  PassScratch scratch;
  int ranges;  // the ranges of the step's division (PairList::part_grain.size() - 1)
};

// A thread's sums over one step: the largest overlap ratio, the contacts, and the largest
// squared displacement of its grains since the list build [m^2].
struct StepSums {
  double overlap = 0, disp2 = 0;
  int64_t contacts = 0;
};

// The history and outputs of a PairList or a WallPairList.
template <class List>
ContactArrays contact_arrays(List& L) {
  return {L.fs_x.data(), L.fs_y.data(), L.fs_z.data(), L.m_x.data(), L.m_y.data(), L.m_z.data(),
          L.m_tw.data(), L.n_x.data(), L.n_y.data(), L.n_z.data(), L.fn.data(),  L.f_x.data(),
          L.f_y.data(), L.f_z.data()};
}

inline StepViews make_step_views(const Model& m, State& s, const LawParams& law) {
  StepViews v;
  v.g = {s.x.data(),  s.y.data(),  s.z.data(),  s.vx.data(), s.vy.data(),  s.vz.data(),
         s.wx.data(), s.wy.data(), s.wz.data(), s.fx.data(), s.fy.data(),  s.fz.data(),
         s.tx.data(), s.ty.data(), s.tz.data(), s.qw.data(), s.qx.data(),  s.qy.data(),
         s.qz.data(), s.rot_z.data(), s.x_ref.data(), s.y_ref.data(), s.z_ref.data(),
         m.radius.data(), m.mass.data(), m.inv_mass.data(), m.inv_inertia.data(),
         m.blocked.data(), m.attached_wall.data(), m.attached_grains.data(),
         m.attached_grains.size()};
  PairList& P = s.pairs;
  static_cast<ContactArrays&>(v.p) = contact_arrays(P);
  v.p.i = P.i.data(); v.p.j = P.j.data();
  v.p.kn = P.kn.data(); v.p.inv_rmin = P.inv_rmin.data(); v.p.ra = P.ra.data(); v.p.rb = P.rb.data();
  v.p.ti_x = P.ti_x.data(); v.p.ti_y = P.ti_y.data(); v.p.ti_z = P.ti_z.data();
  v.p.tj_x = P.tj_x.data(); v.p.tj_y = P.tj_y.data(); v.p.tj_z = P.tj_z.data();
  v.p.in_off = P.in_off.data(); v.p.in_k = P.in_k.data();
  v.p.part_grain = P.part_grain.data(); v.p.part_pair = P.part_pair.data();
  v.p.part_pass = P.part_pass.data();
  v.p.cross_off = P.cross_off.data(); v.p.cross = P.cross.data();
  v.p.cross_in_off = P.cross_in_off.data(); v.p.cross_in = P.cross_in.data();
  WallPairList& W = s.wall_pairs;
  static_cast<ContactArrays&>(v.w) = contact_arrays(W);
  v.w.g = W.g.data(); v.w.w = W.w.data(); v.w.off = W.off.data();
  v.w.walls = m.walls.data(); v.w.tan_mu = m.wall_tan_mu.data();
  v.w.frictionless = m.walls_frictionless;
  v.w.dx = s.wall_dx.data(); v.w.dy = s.wall_dy.data(); v.w.dz = s.wall_dz.data();
  v.w.vx = s.wall_vx.data(); v.w.vy = s.wall_vy.data(); v.w.vz = s.wall_vz.data();
  v.prm = {law, s.dt, m.numerics.damping, {m.gravity[0], m.gravity[1], m.gravity[2]},
           m.numerics.orientations};
  v.scratch = {s.pass_state.data(), s.pass_sums.data()};
  v.ranges = static_cast<int>(P.part_grain.size()) - 1;
  return v;
}

}  // namespace dem
