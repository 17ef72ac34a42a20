// contact_law.h: the linear contact law with Mohr-Coulomb friction and contact moments of the
// paper (section 2, eqs. 1-6), as small inline kernels shared by grain-grain and grain-wall
// contacts. No virtual call per contact: the caller's loop is templated on the features in use.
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
#pragma once
#include <algorithm>
#include <cmath>

namespace dem {

struct LawParams {
  double E_c, nu_c, tan_mu, beta, eta;
  bool rolling_min_radius;  // eq. 6 radius: false = (Ra+Rb)/2 (paper), true = min(Ra,Rb) (YADE)
  bool twisting;            // twisting moment about n with stiffness K_r and the same cap
};

// Rolling-cap radius of eq. 6.
inline double rolling_radius(const LawParams& p, double ra, double rb) {
  return p.rolling_min_radius ? (ra < rb ? ra : rb) : 0.5 * (ra + rb);
}

// Planar kernel: n = (nx, ny, 0), rotations about z only. Then dXs lies along t = e_z x n, so the
// stored spring is one signed scalar `ft` (force on b along t): carried into the new tangent
// plane exactly by construction. dv = vb - va (in-plane), wa/wb angular velocities about z.
// Outputs the force on b (fx, fy) and the torques about z on a and b.
// `kn` is the normal stiffness K_n = E_c 2RaRb/(Ra+Rb) of eq. 3, precomputed by the caller
// (PairList::kn; E_c R for a wall).
template <bool kRolling>
inline double planar_contact_kn(const LawParams& p, double tan_mu, double kn, double nx, double ny,
                                double U, double ra, double rb, double dvx, double dvy, double wa,
                                double wb, double dt, double& ft, double& mz, double& fx,
                                double& fy, double& ta, double& tb) {
  const double ks = p.nu_c * kn;                             // eq. 3
  const double fn = kn * U;                                  // eq. 1
  // tangential relative velocity of b's contact point w.r.t. a's: (vb + wb x (-rb n)) -
  // (va + wa x (ra n)); with w x n = w t in the plane this is dv.t - (ra wa + rb wb)
  const double tx = -ny, ty = nx;
  const double vt = dvx * tx + dvy * ty - (ra * wa + rb * wb);
  ft -= ks * vt * dt;                                        // eq. 2
  const double cap = fn * tan_mu;                            // eq. 4
  ft = std::min(std::max(ft, -cap), cap);                    // branch-free clamp
  fx = fn * nx + ft * tx;
  fy = fn * ny + ft * ty;
  // torque of the tangential force: branch (ra - U/2) n for a (force -ft t), -(rb - U/2) n for b
  // (force +ft t); n x t = e_z
  ta = -(ra - 0.5 * U) * ft;
  tb = -(rb - 0.5 * U) * ft;
  if (kRolling) {
    const double kr = p.beta * ks * ra * rb;                 // eq. 5
    mz -= kr * (wb - wa) * dt;                               // bending = whole z rotation
    const double mcap = p.eta * rolling_radius(p, ra, rb) * fn;  // eq. 6
    mz = std::min(std::max(mz, -mcap), mcap);
    tb += mz;
    ta -= mz;
  }
  return fn;
}

// The same with K_n computed here from the radii (eq. 3).
template <bool kRolling>
inline double planar_contact(const LawParams& p, double tan_mu, double nx, double ny, double U,
                             double ra, double rb, double dvx, double dvy, double wa, double wb,
                             double dt, double& ft, double& mz, double& fx, double& fy,
                             double& ta, double& tb) {
  const double kn = p.E_c * 2.0 * ra * rb / (ra + rb);      // eq. 3
  return planar_contact_kn<kRolling>(p, tan_mu, kn, nx, ny, U, ra, rb, dvx, dvy, wa, wb, dt, ft,
                                     mz, fx, fy, ta, tb);
}

// General 3D kernel. History: fs (tangential spring on b), m (bending moment on b), mtw (twisting
// moment on b about n), np (normal of the previous step; zero on a new contact).
// dv = vb - va; wa, wb angular velocities. Outputs force on b, torques on a and b.
template <bool kRolling>
inline double spatial_contact(const LawParams& p, double tan_mu, const double n[3], double U,
                              double ra, double rb, const double dv[3], const double wa[3],
                              const double wb[3], double dt, double fs[3], double mb[3],
                              double& mtw, double np[3], double f[3], double ta[3], double tb[3]) {
  const double kn = p.E_c * 2.0 * ra * rb / (ra + rb);
  const double ks = p.nu_c * kn;
  const double fn = kn * U;
  // carry the stored spring and moment into the current tangent plane: rotation by the change of
  // normal (np x n) and by the mean spin about the normal (YADE ScGeom::rotate, first order)
  const double ax = np[1] * n[2] - np[2] * n[1], ay = np[2] * n[0] - np[0] * n[2],
               az = np[0] * n[1] - np[1] * n[0];
  const double spin = 0.5 * dt * ((wa[0] + wb[0]) * n[0] + (wa[1] + wb[1]) * n[1] + (wa[2] + wb[2]) * n[2]);
  const double rx = ax + spin * n[0], ry = ay + spin * n[1], rz = az + spin * n[2];
  // v <- v - v x r, then drop the normal component and restore the length: a rotation, which
  // keeps the spring's magnitude (YADE's first-order update alone shrinks it by O(|r|^2))
  auto rotate = [&](double v[3]) {
    const double l2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (l2 == 0) return;
    const double cx = v[1] * rz - v[2] * ry, cy = v[2] * rx - v[0] * rz, cz = v[0] * ry - v[1] * rx;
    v[0] -= cx; v[1] -= cy; v[2] -= cz;
    const double vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
    v[0] -= vn * n[0]; v[1] -= vn * n[1]; v[2] -= vn * n[2];
    const double m2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (m2 > 0) {
      const double sc = std::sqrt(l2 / m2);
      v[0] *= sc; v[1] *= sc; v[2] *= sc;
    }
  };
  rotate(fs);
  // relative velocity at the contact: (vb + wb x (-rb n)) - (va + wa x (ra n))
  const double wsx = ra * wa[0] + rb * wb[0], wsy = ra * wa[1] + rb * wb[1], wsz = ra * wa[2] + rb * wb[2];
  double vr[3] = {dv[0] - (wsy * n[2] - wsz * n[1]), dv[1] - (wsz * n[0] - wsx * n[2]),
                  dv[2] - (wsx * n[1] - wsy * n[0])};
  const double vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
  for (int k = 0; k < 3; ++k) fs[k] -= ks * (vr[k] - vn * n[k]) * dt;  // eq. 2
  const double cap = fn * tan_mu;                                        // eq. 4
  const double fsn2 = fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2];
  if (fsn2 > cap * cap) {
    const double sc = cap / std::sqrt(fsn2);
    for (int k = 0; k < 3; ++k) fs[k] *= sc;
  }
  for (int k = 0; k < 3; ++k) f[k] = fn * n[k] + fs[k];
  // torques of the tangential force about each centre (branches (ra-U/2) n and -(rb-U/2) n)
  const double la = ra - 0.5 * U, lb = rb - 0.5 * U;
  const double cx = n[1] * fs[2] - n[2] * fs[1], cy = n[2] * fs[0] - n[0] * fs[2],
               cz = n[0] * fs[1] - n[1] * fs[0];  // n x fs
  ta[0] = -la * cx; ta[1] = -la * cy; ta[2] = -la * cz;  // (la n) x (-fs)
  tb[0] = -lb * cx; tb[1] = -lb * cy; tb[2] = -lb * cz;  // (-lb n) x (fs)
  if (kRolling) {
    const double kr = p.beta * ks * ra * rb;  // eq. 5
    rotate(mb);
    double th[3] = {(wb[0] - wa[0]) * dt, (wb[1] - wa[1]) * dt, (wb[2] - wa[2]) * dt};
    const double tw = th[0] * n[0] + th[1] * n[1] + th[2] * n[2];
    for (int k = 0; k < 3; ++k) mb[k] -= kr * (th[k] - tw * n[k]);  // bending part (eq. 5)
    const double mcap = p.eta * rolling_radius(p, ra, rb) * fn;      // eq. 6
    const double mn2 = mb[0] * mb[0] + mb[1] * mb[1] + mb[2] * mb[2];
    if (mn2 > mcap * mcap) {
      const double sc = mcap / std::sqrt(mn2);
      for (int k = 0; k < 3; ++k) mb[k] *= sc;
    }
    for (int k = 0; k < 3; ++k) { tb[k] += mb[k]; ta[k] -= mb[k]; }
    if (p.twisting) {
      mtw -= kr * tw;
      if (mtw > mcap) mtw = mcap; else if (mtw < -mcap) mtw = -mcap;
      for (int k = 0; k < 3; ++k) { tb[k] += mtw * n[k]; ta[k] -= mtw * n[k]; }
    }
  }
  np[0] = n[0]; np[1] = n[1]; np[2] = n[2];
  return fn;
}

// The general 3D kernel written without branches, for the vectorised pass of the 3D step
// (simulation.cc, spatial_pair_pass): every branch of spatial_contact above becomes a select
// between the values that both of its sides compute, so that the result is that of
// spatial_contact to the bit (Specialisation.VectorLoopsMatchScalarLoopsToTheBit). K_n is given
// (PairList::kn, computed by the same expression as above), the twisting moment is chosen at
// compile time (a flag read in the loop keeps the compiler from vectorising it), and every
// vector is three scalars (GCC does not vectorise a loop with small arrays in it).
// In: the normal (nx, ny, nz), dv = vb - va, the spins wa and wb. In and out: the history
// (fs, mb, mtw, and the previous normal np, which becomes n). Out: the force on b (f) and the
// torques on a (ta) and b (tb).
#if defined(__GNUC__)
#define DEMD_ALWAYS_INLINE inline __attribute__((always_inline))
#else
#define DEMD_ALWAYS_INLINE inline
#endif
template <bool kRolling, bool kTwisting>
DEMD_ALWAYS_INLINE double spatial_contact_select(
    const LawParams& p, double tan_mu, double kn, double nx, double ny, double nz, double U,
    double ra, double rb, double dvx, double dvy, double dvz, double wax, double way, double waz,
    double wbx, double wby, double wbz, double dt, double& fsx, double& fsy, double& fsz,
    double& mbx, double& mby, double& mbz, double& mtw, double& npx, double& npy, double& npz,
    double& fx, double& fy, double& fz, double& tax, double& tay, double& taz, double& tbx,
    double& tby, double& tbz) {
  const double ks = p.nu_c * kn;
  const double fn = kn * U;
  const double ax = npy * nz - npz * ny, ay = npz * nx - npx * nz, az = npx * ny - npy * nx;
  const double spin = 0.5 * dt * ((wax + wbx) * nx + (way + wby) * ny + (waz + wbz) * nz);
  const double rx = ax + spin * nx, ry = ay + spin * ny, rz = az + spin * nz;
  // spatial_contact's rotate: a zero vector is left as it is (there, an early return), and the
  // length is restored only when the rotated vector is not zero
  auto rotate = [&](double& v0, double& v1, double& v2) {
    const double l2 = v0 * v0 + v1 * v1 + v2 * v2;
    const double cx = v1 * rz - v2 * ry, cy = v2 * rx - v0 * rz, cz = v0 * ry - v1 * rx;
    double u0 = v0 - cx, u1 = v1 - cy, u2 = v2 - cz;
    const double vn = u0 * nx + u1 * ny + u2 * nz;
    u0 = u0 - vn * nx; u1 = u1 - vn * ny; u2 = u2 - vn * nz;
    const double m2 = u0 * u0 + u1 * u1 + u2 * u2;
    const double sc = std::sqrt(l2 / m2);
    const bool restore = m2 > 0, zero = l2 == 0;
    u0 = restore ? u0 * sc : u0; u1 = restore ? u1 * sc : u1; u2 = restore ? u2 * sc : u2;
    v0 = zero ? v0 : u0; v1 = zero ? v1 : u1; v2 = zero ? v2 : u2;
  };
  rotate(fsx, fsy, fsz);
  const double wsx = ra * wax + rb * wbx, wsy = ra * way + rb * wby, wsz = ra * waz + rb * wbz;
  const double vrx = dvx - (wsy * nz - wsz * ny), vry = dvy - (wsz * nx - wsx * nz),
               vrz = dvz - (wsx * ny - wsy * nx);
  const double vn = vrx * nx + vry * ny + vrz * nz;
  fsx -= ks * (vrx - vn * nx) * dt;  // eq. 2
  fsy -= ks * (vry - vn * ny) * dt;
  fsz -= ks * (vrz - vn * nz) * dt;
  const double cap = fn * tan_mu;  // eq. 4
  const double fsn2 = fsx * fsx + fsy * fsy + fsz * fsz;
  const double fsc = cap / std::sqrt(fsn2);
  const bool slide = fsn2 > cap * cap;
  fsx = slide ? fsx * fsc : fsx; fsy = slide ? fsy * fsc : fsy; fsz = slide ? fsz * fsc : fsz;
  fx = fn * nx + fsx; fy = fn * ny + fsy; fz = fn * nz + fsz;
  const double la = ra - 0.5 * U, lb = rb - 0.5 * U;
  const double cx = ny * fsz - nz * fsy, cy = nz * fsx - nx * fsz, cz = nx * fsy - ny * fsx;
  tax = -la * cx; tay = -la * cy; taz = -la * cz;
  tbx = -lb * cx; tby = -lb * cy; tbz = -lb * cz;
  if (kRolling) {
    const double kr = p.beta * ks * ra * rb;  // eq. 5
    rotate(mbx, mby, mbz);
    const double thx = (wbx - wax) * dt, thy = (wby - way) * dt, thz = (wbz - waz) * dt;
    const double tw = thx * nx + thy * ny + thz * nz;
    mbx -= kr * (thx - tw * nx);  // eq. 5
    mby -= kr * (thy - tw * ny);
    mbz -= kr * (thz - tw * nz);
    const double mcap = p.eta * rolling_radius(p, ra, rb) * fn;  // eq. 6
    const double mn2 = mbx * mbx + mby * mby + mbz * mbz;
    const double msc = mcap / std::sqrt(mn2);
    const bool roll = mn2 > mcap * mcap;
    mbx = roll ? mbx * msc : mbx; mby = roll ? mby * msc : mby; mbz = roll ? mbz * msc : mbz;
    tbx += mbx; tax -= mbx;
    tby += mby; tay -= mby;
    tbz += mbz; taz -= mbz;
    if (kTwisting) {
      const double t = mtw - kr * tw;
      mtw = t > mcap ? mcap : (t < -mcap ? -mcap : t);
      tbx += mtw * nx; tax -= mtw * nx;
      tby += mtw * ny; tay -= mtw * ny;
      tbz += mtw * nz; taz -= mtw * nz;
    }
  }
  npx = nx; npy = ny; npz = nz;
  return fn;
}

}  // namespace dem
