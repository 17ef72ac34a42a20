// contact_law.h: the linear contact law with Mohr-Coulomb friction and contact moments of the
// paper (section 2, eqs. 1-6), as small inline kernels shared by grain-grain and grain-wall
// contacts. No virtual call per contact: the caller's loop is templated on the features in use.
// Each law is written once, for every loop of the step: planar_contact_kn (the layer) has no
// branch, and spatial_contact (3D) takes its branches through a policy, Branches in the per-pair
// loops and Selects in the vectorised pass.
//
// Conventions (one contact between grain a, "i", and b, "j"; b may be a wall acting as a grain):
//   n    unit normal from a's centre towards b's centre (for a wall: from the grain into the wall)
//   U    penetration depth Ra + Rb - |xb - xa| > 0 (eq. 1)
//   Fn   = K_n U, the normal force magnitude; force on b is +Fn n, on a -Fn n (no tension)
//   Fs   tangential spring force on b, incremented by -K_s dXs (eq. 2), dXs the tangential
//        relative displacement of b's contact point with respect to a's, capped by eq. 4
//   M    contact moment on b, incremented by -K_r dtheta (eq. 5), dtheta the bending part of the
//        relative rotation increment (wb - wa) dt, capped by eq. 6
//   a gets -Fs and -M (action and reaction).
// Relative velocity at the contact uses the grain radii as lever arms (YADE's
// avoidGranularRatcheting default); torques of the tangential force use the contact point at the
// middle of the overlap, branch lengths Ra - U/2 and Rb - U/2 (YADE's ScGeom contact point).
// Stiffnesses (eqs. 3 and 5): K_n = E_c 2RaRb/(Ra+Rb), K_s = v_c K_n, K_r = beta K_s Ra Rb.
// The contact moment has three forms (RollingLaw, a template parameter of the kernels: the step
// is compiled for each, docs/physics.md "Rolling-law variants"); the default is eqs. 5-6.
#pragma once
#include <algorithm>
#include <cmath>
#include <type_traits>

namespace dem {

// The form of the contact moment law, M on b, with theta the bending part of the relative
// rotation of b with respect to a since the contact formed (in the layer: the integral of
// (wb - wa) dt) and M_max = eta R_m |F_n| the cap of eq. 6:
//   kIncremental  M <- clamp(R(M) - K_r dtheta, M_max)      eqs. 5-6 of the paper; YADE's
//                 Law2_ScGeom6D_CohFrictPhys_CohesionMoment with useIncrementalForm (January
//                 2011 on): the cap is irreversible, a moment that slid stays at the cap's
//                 level until the rotation reverses.
//   kElastic      M = -K_r theta, never capped               the moment law of YADE's
//                 CohesiveFrictionalContactLaw up to November 2010 (no plastic limit).
//   kTotal        M = clamp(-K_r theta, M_max)                YADE's total form with the cap
//                 (December 2010 - January 2011, and useIncrementalForm = false since): capped
//                 but not irreversible, M returns to zero when theta does; the history holds
//                 the uncapped -K_r theta, which the cap is applied to at each step.
// kElastic and kTotal store the same history, -K_r theta (K_r is constant over a contact's
// life); in 3D theta is accumulated as the stored moment is, carried into the current tangent
// plane by R() (YADE's total form took it from the orientations since contact: the same in the
// layer, where rotations commute).
enum class RollingLaw { kIncremental, kElastic, kTotal };

struct LawParams {
  double E_c, nu_c, tan_mu, beta, eta;
  bool rolling_min_radius;  // eq. 6 radius: false = (Ra+Rb)/2 (paper), true = min(Ra,Rb) (YADE)
  bool twisting;            // twisting moment about n with stiffness K_r and the same cap
  // Normal viscous damping ratio zeta [-] of the planar law (0: none, the paper's law): a dashpot
  // c_n = 2 zeta sqrt(m_eff K_n) beside the normal spring, numerics.contact_damping.
  double contact_damping = 0;
};

// Rolling-cap radius of eq. 6.
inline double rolling_radius(const LawParams& p, double ra, double rb) {
  return p.rolling_min_radius ? (ra < rb ? ra : rb) : 0.5 * (ra + rb);
}

// Planar kernel, the one law of the layer's step for every loop (the per-pair loops, the wall
// contacts and the vectorised pass call it): it has no branch, so the vectorised pass needs no
// other form. n = (nx, ny, 0), rotations about z only. Then dXs lies along t = e_z x n, so the
// stored spring is one signed scalar `ft` (force on b along t): carried into the new tangent
// plane exactly by construction. dv = vb - va (in-plane), wa/wb angular velocities about z.
// Outputs the force on b (fx, fy) and the torques about z on a and b; returns K_n U.
// `kn` is the normal stiffness K_n = E_c 2RaRb/(Ra+Rb) of eq. 3, precomputed by the caller
// (PairList::kn; E_c R for a wall).
//
// kViscous adds a normal dashpot to the spring, not part of the paper's law (a numerical
// option, numerics.contact_damping; docs/physics.md "Contact damping"): the linear
// spring-dashpot of Cundall & Strack (1979, Geotechnique 29(1), eq. 6),
//   F_n = max(K_n U + c_n dU/dt, 0),  c_n = 2 zeta sqrt(m_eff K_n),  dU/dt = -dv.n,
// m_eff = ma mb / (ma + mb) the pair's reduced mass (inv_m = 1/ma + 1/mb; 0 between two grains of
// infinite mass: no dashpot), clamped so that the dashpot never pulls (no tension, as eq. 1).
// A head-on collision then rebounds with e = exp(-(zeta/w)(pi - atan(2 zeta w / (w^2 - zeta^2)))),
// w = sqrt(1 - zeta^2), for zeta < 1/sqrt(2): the contact ends when the clamped force vanishes
// (Schwager & Poeschel 2007, Phys. Rev. E 75, 051304). The friction and moment caps (eqs. 4 and
// 6) keep the spring's K_n U, so the dashpot changes no plastic limit.
template <bool kRolling, RollingLaw kLaw = RollingLaw::kIncremental, bool kViscous = false>
inline double planar_contact_kn(const LawParams& p, double tan_mu, double kn, double nx, double ny,
                                double U, double ra, double rb, double dvx, double dvy, double wa,
                                double wb, double dt, double& ft, double& mz, double& fx,
                                double& fy, double& ta, double& tb, double inv_m = 0) {
  const double ks = p.nu_c * kn;                             // eq. 3
  const double fn = kn * U;                                  // eq. 1
  double fn_total = fn;                                      // spring, and the dashpot's part
  if constexpr (kViscous) {
    const double m_eff = inv_m > 0 ? 1.0 / inv_m : 0.0;
    const double cn = 2.0 * p.contact_damping * std::sqrt(m_eff * kn);
    // only while the spheres overlap: a pair apart (U = 0 in the vectorised pass) has no force
    fn_total = U > 0 ? std::max(fn - cn * (dvx * nx + dvy * ny), 0.0) : 0.0;
  }
  // tangential relative velocity of b's contact point w.r.t. a's: (vb + wb x (-rb n)) -
  // (va + wa x (ra n)); with w x n = w t in the plane this is dv.t - (ra wa + rb wb)
  const double tx = -ny, ty = nx;
  const double vt = dvx * tx + dvy * ty - (ra * wa + rb * wb);
  ft -= ks * vt * dt;                                        // eq. 2
  const double cap = fn * tan_mu;                            // eq. 4
  ft = std::min(std::max(ft, -cap), cap);                    // branch-free clamp
  fx = fn_total * nx + ft * tx;
  fy = fn_total * ny + ft * ty;
  // torque of the tangential force: branch (ra - U/2) n for a (force -ft t), -(rb - U/2) n for b
  // (force +ft t); n x t = e_z
  ta = -(ra - 0.5 * U) * ft;
  tb = -(rb - 0.5 * U) * ft;
  if (kRolling) {
    const double kr = p.beta * ks * ra * rb;                 // eq. 5
    mz -= kr * (wb - wa) * dt;                               // bending = whole z rotation
    const double mcap = p.eta * rolling_radius(p, ra, rb) * fn;  // eq. 6
    if constexpr (kLaw == RollingLaw::kIncremental) {
      mz = std::min(std::max(mz, -mcap), mcap);              // the stored moment is capped
      tb += mz;
      ta -= mz;
    } else if constexpr (kLaw == RollingLaw::kElastic) {
      tb += mz;                                              // -K_r theta, no cap
      ta -= mz;
    } else {
      const double m = std::min(std::max(mz, -mcap), mcap);  // the applied moment is capped,
      tb += m;                                               // the stored -K_r theta is not
      ta -= m;
    }
  }
  return fn;  // the spring's K_n U: > 0 exactly while the grains overlap (the dashpot is in fx, fy)
}

// The normal stiffness K_n = E_c 2RaRb/(Ra+Rb) of eq. 3 (PairList::kn holds it per pair).
inline double normal_stiffness(double E_c, double ra, double rb) {
  return E_c * 2.0 * ra * rb / (ra + rb);
}

// The same with K_n computed here from the radii (eq. 3).
template <bool kRolling, RollingLaw kLaw = RollingLaw::kIncremental>
inline double planar_contact(const LawParams& p, double tan_mu, double nx, double ny, double U,
                             double ra, double rb, double dvx, double dvy, double wa, double wb,
                             double dt, double& ft, double& mz, double& fx, double& fy,
                             double& ta, double& tb) {
  const double kn = normal_stiffness(p.E_c, ra, rb);
  return planar_contact_kn<kRolling, kLaw>(p, tan_mu, kn, nx, ny, U, ra, rb, dvx, dvy, wa, wb, dt,
                                           ft, mz, fx, fy, ta, tb);
}

#if defined(__GNUC__)
#define DEMD_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define DEMD_ALWAYS_INLINE inline
#endif

// f(std::true_type) where the law has the normal dashpot (LawParams::contact_damping > 0),
// f(std::false_type) otherwise: planar_contact_kn's kViscous chosen at a call site from the
// job's numerics, once per call rather than as a branch inside the kernel.
template <class F>
DEMD_ALWAYS_INLINE decltype(auto) with_dashpot(const LawParams& p, F&& f) {
  return p.contact_damping > 0 ? f(std::true_type{}) : f(std::false_type{});
}

// A 3-vector of the general kernel, three named scalars (GCC vectorises no loop that holds a
// small array indexed in a loop; a struct of scalars is split into registers once inlined).
// The operators evaluate each component as written, so a law written with them rounds as the
// same law written out component by component.
struct Vec3 {
  double x, y, z;
};
inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
inline Vec3 operator*(const Vec3& a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// How the general kernel takes its branches, a policy of the kernel's template: `when(c, v, f)`
// applies f to v when c holds. Branches does it with a branch (the per-pair loops, which skip
// the work of a branch not taken); Selects computes f(v) always and chooses between v and f(v)
// without a branch (the vectorised pass: a loop with branches does not vectorise). The values
// are the same to the bit either way (ContactLaw.SpatialKernelBranchesAndSelectsAgreeToTheBit,
// Specialisation.VectorLoopsMatchScalarLoopsToTheBit).
struct Branches {
  template <class F>
  static DEMD_ALWAYS_INLINE void when(bool c, Vec3& v, F&& f) {
    if (c) f(v);
  }
};
struct Selects {
  template <class F>
  static DEMD_ALWAYS_INLINE void when(bool c, Vec3& v, F&& f) {
    Vec3 u = v;
    f(u);
    v.x = c ? u.x : v.x; v.y = c ? u.y : v.y; v.z = c ? u.z : v.z;
  }
};

// The history of a contact in the general kernel, carried from step to step: the tangential
// spring on b (fs), the bending moment on b (mb), the twisting moment on b about n (mtw), and
// the normal of the previous step (np; zero on a new contact).
struct SpatialHistory {
  Vec3 fs, mb;
  double mtw;
  Vec3 np;
};
// The kernel's outputs: the force on b and the torques on a and b.
struct SpatialForces {
  Vec3 f, ta, tb;
};

// General 3D kernel, the one law of the 3D step for every loop: the per-pair loops and the wall
// contacts instantiate it with Branches, the vectorised pass (core/pair_stages.h) with Selects.
// n: unit normal, U: overlap, dv = vb - va, wa and wb the angular velocities; `kn` is K_n of
// eq. 3 (PairList::kn, or normal_stiffness). kTwisting adds the twisting moment (a flag read
// in the loop would keep the compiler from vectorising it). Without kRolling the moments of
// the history are left as they are. Without kFriction (for tan_mu = 0 only: the vectorised
// pass of frictionless walls, spatial_wall_pass) the tangential spring is not computed. Always
// inlined: GCC would otherwise call it from the vectorised loop one lane at a time.
template <bool kRolling, bool kTwisting, class Branch,
          RollingLaw kLaw = RollingLaw::kIncremental, bool kFriction = true>
DEMD_ALWAYS_INLINE double spatial_contact(const LawParams& p, double tan_mu, double kn,
                                          const Vec3& n, double U, double ra, double rb,
                                          const Vec3& dv, const Vec3& wa, const Vec3& wb,
                                          double dt, SpatialHistory& h, SpatialForces& out) {
  const double ks = p.nu_c * kn;  // eq. 3
  const double fn = kn * U;       // eq. 1
  // carry the stored spring and moment into the current tangent plane: rotation by the change of
  // normal (np x n) and by the mean spin about the normal (YADE ScGeom::rotate, first order)
  const double spin = 0.5 * dt * dot(wa + wb, n);
  const Vec3 r = cross(h.np, n) + spin * n;
  // v <- v - v x r, then drop the normal component and restore the length: a rotation, which
  // keeps the spring's magnitude (YADE's first-order update alone shrinks it by O(|r|^2)); a
  // zero vector stays as it is, and the length is restored only where the result is not zero
  auto rotate = [&](Vec3& v) {
    const double l2 = dot(v, v);
    Branch::when(l2 != 0, v, [&](Vec3& u) {
      u = u - cross(u, r);
      u = u - dot(u, n) * n;
      const double m2 = dot(u, u);
      Branch::when(m2 > 0, u, [&](Vec3& w) { w = w * std::sqrt(l2 / m2); });
    });
  };
  if constexpr (kFriction) {
    rotate(h.fs);
    // relative velocity at the contact: (vb + wb x (-rb n)) - (va + wa x (ra n))
    const Vec3 vr = dv - cross(ra * wa + rb * wb, n);
    h.fs = h.fs - ks * (vr - dot(vr, n) * n) * dt;  // eq. 2
    const double cap = fn * tan_mu;                  // eq. 4
    const double fsn2 = dot(h.fs, h.fs);
    Branch::when(fsn2 > cap * cap, h.fs, [&](Vec3& v) { v = v * (cap / std::sqrt(fsn2)); });
    out.f = fn * n + h.fs;
    // torques of the tangential force about each centre (branches (ra-U/2) n and -(rb-U/2) n)
    const double la = ra - 0.5 * U, lb = rb - 0.5 * U;
    const Vec3 c = cross(n, h.fs);
    out.ta = -la * c;  // (la n) x (-fs)
    out.tb = -lb * c;  // (-lb n) x (fs)
  } else {
    // tan_mu = 0 (the caller's promise): eq. 4's cap is zero, so the spring of eq. 2 is capped
    // to zero at every step and the tangential force and its torques vanish. The same values
    // as the branch above with tan_mu = 0, but for the signs of zeros (that branch leaves the
    // spring's components as +-0, and adds them to the force) and for a spring whose squared
    // length underflows to 0 (every component below about 1e-162 N), which that branch keeps
    // uncapped and this one zeroes (as NormalPassPair)
    (void)tan_mu; (void)dv;
    h.fs = {0.0, 0.0, 0.0};
    out.f = fn * n;
    out.ta = {0.0, 0.0, 0.0};
    out.tb = {0.0, 0.0, 0.0};
  }
  if (kRolling) {
    const double kr = p.beta * ks * ra * rb;  // eq. 5
    rotate(h.mb);
    const Vec3 th = (wb - wa) * dt;
    const double tw = dot(th, n);
    h.mb = h.mb - kr * (th - tw * n);                             // bending part (eq. 5)
    const double mcap = p.eta * rolling_radius(p, ra, rb) * fn;  // eq. 6
    const double mn2 = dot(h.mb, h.mb);
    auto cap_moment = [&](Vec3& v) { v = v * (mcap / std::sqrt(mn2)); };
    if constexpr (kLaw == RollingLaw::kIncremental) {
      Branch::when(mn2 > mcap * mcap, h.mb, cap_moment);  // the stored moment is capped
      out.tb = out.tb + h.mb;
      out.ta = out.ta - h.mb;
    } else {
      Vec3 m = h.mb;  // kElastic: -K_r theta as it is; kTotal: capped, the stored one not
      if constexpr (kLaw == RollingLaw::kTotal) Branch::when(mn2 > mcap * mcap, m, cap_moment);
      out.tb = out.tb + m;
      out.ta = out.ta - m;
    }
    if (kTwisting) {
      const double t = h.mtw - kr * tw;
      const double tc = t > mcap ? mcap : (t < -mcap ? -mcap : t);
      double ma;  // the applied twisting moment; the stored one as the bending one
      if constexpr (kLaw == RollingLaw::kIncremental) {
        h.mtw = tc;
        ma = tc;
      } else {
        h.mtw = t;
        ma = kLaw == RollingLaw::kTotal ? tc : t;
      }
      out.tb = out.tb + ma * n;
      out.ta = out.ta - ma * n;
    }
  }
  h.np = n;
  return fn;
}

}  // namespace dem
