// grain_stages.h: stages 3 and 4 of the step, per grain of a range: its wall contacts (the wall
// acting as a grain of the same radius, core/contact_law.h) and its motion: gravity, Cundall
// local damping and the leapfrog update (eq. 7), the orientation in 3D, and the displacement
// since the list build. The vectorised steps integrate with a branch-free loop
// (planar_integrate in the layer, spatial_integrate in 3D); the per-pair loops' variants with
// the per-grain loop (grain_motion).
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/contact_law.h"
#include "core/pair_stages.h"
#include "core/step_views.h"

namespace dem {

// Cundall local non-viscous damping (eq. 7) applied to one acceleration component a, with the
// velocity at the current time estimated as v(t) = v(t - dt/2) + a dt/2 (YADE NewtonIntegrator).
// F_damped = F - alpha sgn(v) |F| = F (1 - alpha sgn(F v)).
inline double damp(double a, double v_half, double dt, double alpha) {
  const double v = v_half + 0.5 * dt * a;
  const double fv = a * v;
  const double sgn = static_cast<double>((fv > 0) - (fv < 0));
  return a * (1.0 - alpha * sgn);
}

// The same written with selects, which the vectoriser accepts (the integer form above is the
// faster one in scalar code); the result is the same to the bit.
inline double damp_select(double a, double v_half, double dt, double alpha) {
  const double v = v_half + 0.5 * dt * a;
  const double fv = a * v;
  const double sgn = (fv > 0 ? 1.0 : 0.0) - (fv < 0 ? 1.0 : 0.0);
  return a * (1.0 - alpha * sgn);
}

// The same update without a branch, for the vectorised integration passes: the new velocity,
// or v itself where the component is fixed (blocked).
template <bool kDamping>
DEMD_ALWAYS_INLINE double advanced_select(double v, double a, double dt, double alpha, bool fixed) {
  if (kDamping) a = damp_select(a, v, dt, alpha);
  const double nv = v + dt * a;
  return fixed ? v : nv;
}

// Leapfrog update of one translational or rotational component (blocked components keep their
// prescribed velocity).
template <bool kDamping>
inline void advance(double& v, double a, double dt, double alpha, bool blocked) {
  if (blocked) return;
  if (kDamping) a = damp(a, v, dt, alpha);
  v += dt * a;
}

// Grain i's distance from wall w's plane [m] in `dist`; whether it touches the wall: closer than
// its radius and, for a wall of finite extent, with its centre within the extent.
template <bool kPlanar>
inline bool wall_gap(const GrainArrays& g, const WallArrays& W, uint32_t w, uint32_t i,
                     double& dist) {
  const Wall& wl = W.walls[w];
  dist = (g.x[i] - wl.point[0] - W.dx[w]) * wl.normal[0] +
         (g.y[i] - wl.point[1] - W.dy[w]) * wl.normal[1] +
         (kPlanar ? 0.0 : (g.z[i] - wl.point[2] - W.dz[w]) * wl.normal[2]);
  bool inside = dist < g.radius[i];
  if (inside && wl.extent_axis >= 0) {
    const double c = wl.extent_axis == 0 ? g.x[i] - W.dx[w]
                   : wl.extent_axis == 1 ? g.y[i] - W.dy[w] : g.z[i] - W.dz[w];
    inside = c >= wl.extent_lo && c <= wl.extent_hi;
  }
  return inside;
}

// Stage 3 for grain-wall contact k of grain i, added to the grain's sums f and t: the wall is
// grain "b" with the grain's radius and zero spin (K_n = E_c R). A contact outside the wall's
// extent, or apart, has no force and loses its history.
template <class V>
void wall_contact(const StepViews& v, uint32_t k, uint32_t i, Vec3& f, Vec3& t, StepSums& sums) {
  constexpr bool kPlanar = V::kPlanar;
  const GrainArrays& g = v.g;
  const WallArrays& W = v.w;
  const LawParams& lp = v.prm.law;
  const uint32_t w = W.w[k];
  const Wall& wl = W.walls[w];
  const double ra = g.radius[i];
  double dist;
  if (!wall_gap<kPlanar>(g, W, w, i, dist)) {
    if (W.fn[k] != 0) W.clear(k);  // (fn == 0: already apart, the history is zero)
    return;
  }
  const double U = ra - dist;
  sums.overlap = std::max(sums.overlap, U / ra);
  const double tmu = W.tan_mu[w];
  const double dt = v.prm.dt;
  if constexpr (kPlanar) {
    double bx, by, ta, tb;
    // the wall has infinite mass: the dashpot's reduced mass is the grain's
    W.fn[k] = with_dashpot(lp, [&](auto viscous) {
      return planar_contact_kn<V::kRolling, V::kLaw, decltype(viscous)::value>(
          lp, tmu, lp.E_c * ra, -wl.normal[0], -wl.normal[1], U, ra, ra, W.vx[w] - g.vx[i],
          W.vy[w] - g.vy[i], g.wz[i], 0.0, dt, W.fs_x[k], W.m_z[k], bx, by, ta, tb, g.inv_mass[i]);
    });
    W.f_x[k] = -bx; W.f_y[k] = -by;
    f.x -= bx; f.y -= by; t.z += ta;
  } else {
    SpatialHistory h{{W.fs_x[k], W.fs_y[k], W.fs_z[k]}, {W.m_x[k], W.m_y[k], W.m_z[k]}, W.m_tw[k],
                     {W.n_x[k], W.n_y[k], W.n_z[k]}};
    SpatialForces o;
    W.fn[k] = spatial_contact_branches<V::kRolling, V::kLaw>(
        lp, tmu, normal_stiffness(lp.E_c, ra, ra), {-wl.normal[0], -wl.normal[1], -wl.normal[2]},
        U, ra, ra, {W.vx[w] - g.vx[i], W.vy[w] - g.vy[i], W.vz[w] - g.vz[i]},
        {g.wx[i], g.wy[i], g.wz[i]}, {0.0, 0.0, 0.0}, dt, h, o);
    W.fs_x[k] = h.fs.x; W.fs_y[k] = h.fs.y; W.fs_z[k] = h.fs.z;
    W.m_x[k] = h.mb.x; W.m_y[k] = h.mb.y; W.m_z[k] = h.mb.z; W.m_tw[k] = h.mtw;
    W.n_x[k] = h.np.x; W.n_y[k] = h.np.y; W.n_z[k] = h.np.z;
    W.f_x[k] = -o.f.x; W.f_y[k] = -o.f.y; W.f_z[k] = -o.f.z;
    f = f - o.f;
    t = t + o.ta;
  }
}

// The half-angle h = |w| dt / 2 below which the orientation update takes sin(h)/(2h) and cos(h)
// from their Taylor series (through h^8; the first term left out, h^10/10!, is below 3e-20 of
// the result there, far under the rounding of a double), and the exact std::sin and std::cos
// above it (after the vectorised loop, for the few grains that turn by 0.1 rad or more in a
// step). The series needs no square root and vectorises.
constexpr double kSeriesHalfAngle2 = 0.05 * 0.05;

// sin(h)/(2h) and cos(h) from their Taylor series in h2 = h^2 (for h2 < kSeriesHalfAngle2):
// Horner's form of sin(h)/h = 1 - h2/3! + h2^2/5! - h2^3/7! + h2^4/9! and cos(h) = 1 - h2/2! +
// h2^2/4! - h2^3/6! + h2^4/8!. (Functions of values that return one: a simd loop gives every
// local whose address is taken an array per lane, which kept the loop from vectorising.)
DEMD_ALWAYS_INLINE double series_sin_over_angle(double h2) {
  return 0.5 * (1.0 - h2 * (1.0 / 6) * (1.0 - h2 * (1.0 / 20) * (1.0 - h2 * (1.0 / 42) *
                                                                         (1.0 - h2 * (1.0 / 72)))));
}
DEMD_ALWAYS_INLINE double series_cos(double h2) {
  return 1.0 - h2 * 0.5 * (1.0 - h2 * (1.0 / 12) * (1.0 - h2 * (1.0 / 30) *
                                                           (1.0 - h2 * (1.0 / 56))));
}

// Grain i's orientation turned by the rotation vector (ox, oy, oz) = w dt, given sn = sin(h) /
// |w dt| and cs = cos(h) for h = |w dt| / 2: q <- (cs, sn w dt) q, the quaternion product,
// renormalised; where `turn` is false the orientation is left as it is.
DEMD_ALWAYS_INLINE void turn_quaternion(const GrainArrays& g, std::size_t i, double ox, double oy,
                                        double oz, double sn, double cs, bool turn) {
  const double qw = g.qw[i], qx = g.qx[i], qy = g.qy[i], qz = g.qz[i];
  const double ex = ox * sn, ey = oy * sn, ez = oz * sn;
  const double rw = cs * qw - ex * qx - ey * qy - ez * qz;
  const double rx = cs * qx + ex * qw + ey * qz - ez * qy;
  const double ry = cs * qy - ex * qz + ey * qw + ez * qx;
  const double rz = cs * qz + ex * qy - ey * qx + ez * qw;
  const double nq = 1.0 / std::sqrt(rw * rw + rx * rx + ry * ry + rz * rz);
  g.qw[i] = turn ? rw * nq : qw; g.qx[i] = turn ? rx * nq : qx;
  g.qy[i] = turn ? ry * nq : qy; g.qz[i] = turn ? rz * nq : qz;
}

// The orientation of grain i to t + dt: q <- exp(w dt / 2) q (exact rotation by the angle
// |w| dt; the unit quaternion's exponential map), renormalised. A grain that does not turn (or
// whose spin is not a number) keeps its orientation.
inline void rotate_orientation(const GrainArrays& g, uint32_t i, double dt) {
  const double ox = g.wx[i] * dt, oy = g.wy[i] * dt, oz = g.wz[i] * dt;
  const double a2 = ox * ox + oy * oy + oz * oz;
  if (!(a2 > 0)) return;
  const double h2 = 0.25 * a2;
  if (h2 < kSeriesHalfAngle2) {
    turn_quaternion(g, i, ox, oy, oz, series_sin_over_angle(h2), series_cos(h2), true);
  } else {
    const double ang = std::sqrt(a2), h = 0.5 * ang;
    turn_quaternion(g, i, ox, oy, oz, std::sin(h) / ang, std::cos(h), true);
  }
}

// Stage 4 of the per-grain loop for grain i, whose sums of contact forces and torques are f and
// t: a grain attached to a wall rides on it rigidly (its contact force recorded, its motion
// prescribed); a free one gets gravity and is integrated by the leapfrog (eq. 7), with its
// blocked components held. Then its position (and in 3D its orientation) to t + dt, and its
// squared displacement since the list build.
template <class V>
void grain_motion(const StepViews& v, uint32_t i, Vec3 f, Vec3 t, StepSums& sums) {
  constexpr bool kPlanar = V::kPlanar, kDamping = V::kDamping;
  const GrainArrays& g = v.g;
  const double dt = v.prm.dt, alpha = v.prm.alpha;
  const int aw = g.attached_wall[i];
  if (aw >= 0) {
    g.fx[i] = f.x; g.fy[i] = f.y; g.fz[i] = f.z; g.tx[i] = t.x; g.ty[i] = t.y; g.tz[i] = t.z;
    g.vx[i] = v.w.vx[aw]; g.vy[i] = v.w.vy[aw]; g.vz[i] = v.w.vz[aw];
    g.wx[i] = g.wy[i] = g.wz[i] = 0;
  } else {
    const double mass = g.mass[i];
    f.x += mass * v.prm.g[0]; f.y += mass * v.prm.g[1]; f.z += mass * v.prm.g[2];
    g.fx[i] = f.x; g.fy[i] = f.y; g.tz[i] = t.z;
    if (!kPlanar) { g.fz[i] = f.z; g.tx[i] = t.x; g.ty[i] = t.y; }  // planar: they stay 0
    const double im = g.inv_mass[i], ii = g.inv_inertia[i];
    const int bl = g.blocked[i];
    advance<kDamping>(g.vx[i], f.x * im, dt, alpha, bl & kDofX);
    advance<kDamping>(g.vy[i], f.y * im, dt, alpha, bl & kDofY);
    advance<kDamping>(g.wz[i], t.z * ii, dt, alpha, bl & kDofRZ);
    if (!kPlanar) {
      advance<kDamping>(g.vz[i], f.z * im, dt, alpha, bl & kDofZ);
      advance<kDamping>(g.wx[i], t.x * ii, dt, alpha, bl & kDofRX);
      advance<kDamping>(g.wy[i], t.y * ii, dt, alpha, bl & kDofRY);
    }
  }
  g.x[i] += dt * g.vx[i];
  g.y[i] += dt * g.vy[i];
  if (!kPlanar) {
    g.z[i] += dt * g.vz[i];
    if (v.prm.orientations) rotate_orientation(g, i, dt);
  }
  g.rot_z[i] += dt * g.wz[i];  // accumulated in-plane rotation, not wrapped
  const double ex = g.x[i] - g.x_ref[i], ey = g.y[i] - g.y_ref[i];
  const double ez = kPlanar ? 0.0 : g.z[i] - g.z_ref[i];
  sums.disp2 = std::max(sums.disp2, ex * ex + ey * ey + ez * ez);
}

// Stage 4 of the layer's vectorised step for the grains [g0, g1): gravity, Cundall damping
// (eq. 7) and the leapfrog update of the in-plane velocities and positions, without branches so
// that the compiler can vectorise it (the same arithmetic as advance() for each grain). A grain
// attached to a wall keeps the velocity it has, which the caller has set to the wall's (and no
// spin), and keeps the contact force without gravity; a blocked component keeps its velocity.
template <bool kDamping>
void planar_integrate(const StepParams prm, const GrainArrays g, std::size_t g0, std::size_t g1,
                      StepSums& sums) {
  const double dt = prm.dt, alpha = prm.alpha, gx = prm.g[0], gy = prm.g[1];
  double md = sums.disp2;
  auto step_v = [&](double v, double a, bool fixed) {
    return advanced_select<kDamping>(v, a, dt, alpha, fixed);
  };
#pragma omp simd reduction(max : md)
  for (std::size_t i = g0; i < g1; ++i) {
    const bool att = g.attached_wall[i] >= 0;
    const double m = g.mass[i];
    const double fxi = g.fx[i], fyi = g.fy[i];
    const double fxg = fxi + m * gx, fyg = fyi + m * gy;
    g.fx[i] = att ? fxi : fxg;
    g.fy[i] = att ? fyi : fyg;
    const double im = g.inv_mass[i], ii = g.inv_inertia[i];
    const int bl = g.blocked[i];
    const double nvx = step_v(g.vx[i], fxg * im, bl & kDofX);
    const double nvy = step_v(g.vy[i], fyg * im, bl & kDofY);
    const double nwz = step_v(g.wz[i], g.tz[i] * ii, bl & kDofRZ);
    // an attached grain's velocity is its wall's, set by the caller (a gather of the wall's
    // velocity here made the loop slower for the few attached grains)
    const double vxi = att ? g.vx[i] : nvx, vyi = att ? g.vy[i] : nvy;
    const double wzi = att ? 0.0 : nwz;
    g.vx[i] = vxi; g.vy[i] = vyi; g.wz[i] = wzi;
    const double xi = g.x[i] + dt * vxi, yi = g.y[i] + dt * vyi;
    g.x[i] = xi; g.y[i] = yi;
    g.rot_z[i] += dt * wzi;  // accumulated in-plane rotation, not wrapped
    const double ex = xi - g.x_ref[i], ey = yi - g.y_ref[i];
    md = std::max(md, ex * ex + ey * ey);
  }
  sums.disp2 = md;
}

// Stage 4 of the 3D vectorised step for the grains [g0, g1), as planar_integrate: gravity,
// Cundall damping (eq. 7) and the leapfrog update of the velocities, spins and positions, and
// the orientation (rotate_orientation's arithmetic, where the model tracks it:
// Numerics::orientations), without branches. A grain attached to a
// wall keeps the velocity the caller has set (its wall's, no spin) and its contact force without
// gravity. The rare grain that turns by more than the series' angle in the step keeps its
// orientation here and is turned by rotate_orientation after the loop: the same result as
// grain_motion's, to the bit.
template <bool kDamping>
void spatial_integrate(const StepParams prm, const GrainArrays g, std::size_t g0, std::size_t g1,
                       StepSums& sums) {
  const double dt = prm.dt, alpha = prm.alpha, gx = prm.g[0], gy = prm.g[1], gz = prm.g[2];
  double md = sums.disp2;
  int64_t wide = 0;  // grains that turn too far for the series
  auto step_v = [&](double v, double a, bool fixed) {
    return advanced_select<kDamping>(v, a, dt, alpha, fixed);
  };
  // the translations, then the rotations, in loops of their own (fewer arrays and live values
  // per loop: one loop spilled its registers)
#pragma omp simd reduction(max : md)
  for (std::size_t i = g0; i < g1; ++i) {
    const bool att = g.attached_wall[i] >= 0;
    const double m = g.mass[i];
    const double fxi = g.fx[i], fyi = g.fy[i], fzi = g.fz[i];
    const double fxg = fxi + m * gx, fyg = fyi + m * gy, fzg = fzi + m * gz;
    g.fx[i] = att ? fxi : fxg;
    g.fy[i] = att ? fyi : fyg;
    g.fz[i] = att ? fzi : fzg;
    const double im = g.inv_mass[i];
    const int bl = g.blocked[i];
    const double nvx = step_v(g.vx[i], fxg * im, bl & kDofX);
    const double nvy = step_v(g.vy[i], fyg * im, bl & kDofY);
    const double nvz = step_v(g.vz[i], fzg * im, bl & kDofZ);
    const double vxi = att ? g.vx[i] : nvx, vyi = att ? g.vy[i] : nvy, vzi = att ? g.vz[i] : nvz;
    g.vx[i] = vxi; g.vy[i] = vyi; g.vz[i] = vzi;
    const double xi = g.x[i] + dt * vxi, yi = g.y[i] + dt * vyi, zi = g.z[i] + dt * vzi;
    g.x[i] = xi; g.y[i] = yi; g.z[i] = zi;
    const double ex = xi - g.x_ref[i], ey = yi - g.y_ref[i], ez = zi - g.z_ref[i];
    md = std::max(md, ex * ex + ey * ey + ez * ez);
  }
#pragma omp simd
  for (std::size_t i = g0; i < g1; ++i) {
    const bool att = g.attached_wall[i] >= 0;
    const double ii = g.inv_inertia[i];
    const int bl = g.blocked[i];
    const double nwx = step_v(g.wx[i], g.tx[i] * ii, bl & kDofRX);
    const double nwy = step_v(g.wy[i], g.ty[i] * ii, bl & kDofRY);
    const double nwz = step_v(g.wz[i], g.tz[i] * ii, bl & kDofRZ);
    const double wxi = att ? 0.0 : nwx, wyi = att ? 0.0 : nwy, wzi = att ? 0.0 : nwz;
    g.wx[i] = wxi; g.wy[i] = wyi; g.wz[i] = wzi;
    g.rot_z[i] += dt * wzi;  // accumulated rotation about z, not wrapped
  }
  sums.disp2 = md;
  if (!prm.orientations) return;  // nothing reads them (Numerics::orientations)
  // the orientations, as rotate_orientation for an angle within the series, in a loop of their
  // own (in the loop above they made the function take about 1.4 times as many of perf's samples
  // on the 3D box); the condition with & (GCC drops the vectorised form of the loop for one
  // written with &&)
#pragma omp simd reduction(+ : wide)
  for (std::size_t i = g0; i < g1; ++i) {
    const double ox = g.wx[i] * dt, oy = g.wy[i] * dt, oz = g.wz[i] * dt;
    const double a2 = ox * ox + oy * oy + oz * oz;
    const double h2 = 0.25 * a2;
    const bool turn = (a2 > 0) & (h2 < kSeriesHalfAngle2);
    wide += h2 >= kSeriesHalfAngle2;
    turn_quaternion(g, i, ox, oy, oz, series_sin_over_angle(h2), series_cos(h2), turn);
  }
  if (wide > 0)
    for (std::size_t i = g0; i < g1; ++i) {
      const double ox = g.wx[i] * dt, oy = g.wy[i] * dt, oz = g.wz[i] * dt;
      if (0.25 * (ox * ox + oy * oy + oz * oz) >= kSeriesHalfAngle2)
        rotate_orientation(g, static_cast<uint32_t>(i), dt);
    }
}

// The 3D grain-wall contacts of a block, copied by scalar loads (as SpatialBlock): the overlap
// (zero where the grain does not touch), the normal from the grain into the wall, the wall's
// velocity relative to the grain's, the grain's spin and radius, the wall's friction; and the
// pass's results for the grains: the force on the wall (b) and the torque on the grain (a).
struct WallBlock {
  static constexpr std::size_t kSize = 128;  // contacts; 13 arrays and 6 of results, 19 KiB
  double U[kSize], nx[kSize], ny[kSize], nz[kSize], dvx[kSize], dvy[kSize], dvz[kSize];
  double wax[kSize], way[kSize], waz[kSize], ra[kSize], tmu[kSize];
  double c[kSize];  // 1 where the grain touches the wall, else 0
  // the results, a struct of their own: GCC drops the vectorised form of a loop that writes
  // into the aggregate it reads
  struct Out {
    double fx[kSize], fy[kSize], fz[kSize], tx[kSize], ty[kSize], tz[kSize];
  };
  DEMD_NO_VECTORIZE_FN void fill(std::size_t n, std::size_t k0, const GrainArrays& g,
                                 const WallArrays& W) {
    DEMD_NO_VECTORIZE_LOOP
    for (std::size_t q = 0; q < n; ++q) {
      const uint32_t i = W.g[k0 + q], w = W.w[k0 + q];
      const Wall& wl = W.walls[w];
      double dist;
      c[q] = wall_gap<false>(g, W, w, i, dist) ? 1.0 : 0.0;
      ra[q] = g.radius[i];
      U[q] = c[q] != 0 ? ra[q] - dist : 0.0;
      nx[q] = -wl.normal[0]; ny[q] = -wl.normal[1]; nz[q] = -wl.normal[2];
      dvx[q] = W.vx[w] - g.vx[i]; dvy[q] = W.vy[w] - g.vy[i]; dvz[q] = W.vz[w] - g.vz[i];
      wax[q] = g.wx[i]; way[q] = g.wy[i]; waz[q] = g.wz[i];
      tmu[q] = W.tan_mu[w];  // (not read by the pass of frictionless walls)
    }
  }
};

// The grain-wall contact k (q of its block) of the 3D vectorised step: wall_contact's law
// (spatial_contact, the wall as grain b of the grain's radius with no spin, K_n = E_c R of eq. 3)
// with Selects, without branches. A contact that does not touch gets zero force and history (as
// wall_contact clears it). Stores the contact's history, fn and force on the grain, and the
// force on the wall and the torque on the grain in the block.
template <bool kRolling, bool kTwisting, RollingLaw kLaw, bool kFriction>
DEMD_ALWAYS_INLINE double wall_pass_contact(const LawParams& lp, double dt, const WallArrays& W,
                                            const WallBlock& blk, WallBlock::Out& out,
                                            std::size_t q, std::size_t k) {
  const bool c = blk.c[q] != 0;
  const double ra = blk.ra[q];
  // the history loaded, then selected: zero where the grain does not touch (without kFriction
  // the spring is zero: spatial_contact sets it without reading it)
  SpatialHistory h{};
  if constexpr (kFriction) {
    const double fs0x = W.fs_x[k], fs0y = W.fs_y[k], fs0z = W.fs_z[k];
    h.fs = {c ? fs0x : 0.0, c ? fs0y : 0.0, c ? fs0z : 0.0};
  }
  const double mb0x = W.m_x[k], mb0y = W.m_y[k], mb0z = W.m_z[k], mtw0 = W.m_tw[k];
  const double np0x = W.n_x[k], np0y = W.n_y[k], np0z = W.n_z[k];
  h.mb = {c ? mb0x : 0.0, c ? mb0y : 0.0, c ? mb0z : 0.0};
  h.mtw = c ? mtw0 : 0.0;
  h.np = {c ? np0x : 0.0, c ? np0y : 0.0, c ? np0z : 0.0};
  SpatialForces o;
  const double fnk = spatial_contact<kRolling, kTwisting, Selects, kLaw, kFriction>(
      lp, blk.tmu[q], normal_stiffness(lp.E_c, ra, ra), {blk.nx[q], blk.ny[q], blk.nz[q]},
      blk.U[q], ra, ra, {blk.dvx[q], blk.dvy[q], blk.dvz[q]}, {blk.wax[q], blk.way[q], blk.waz[q]},
      {0.0, 0.0, 0.0}, dt, h, o);
  W.fn[k] = c ? fnk : 0.0;
  if constexpr (kFriction) {
    W.fs_x[k] = c ? h.fs.x : 0.0; W.fs_y[k] = c ? h.fs.y : 0.0; W.fs_z[k] = c ? h.fs.z : 0.0;
  } else {
    W.fs_x[k] = 0.0; W.fs_y[k] = 0.0; W.fs_z[k] = 0.0;
  }
  W.m_x[k] = c ? h.mb.x : 0.0; W.m_y[k] = c ? h.mb.y : 0.0; W.m_z[k] = c ? h.mb.z : 0.0;
  W.m_tw[k] = c ? h.mtw : 0.0;
  W.n_x[k] = c ? h.np.x : 0.0; W.n_y[k] = c ? h.np.y : 0.0; W.n_z[k] = c ? h.np.z : 0.0;
  W.f_x[k] = c ? -o.f.x : 0.0; W.f_y[k] = c ? -o.f.y : 0.0; W.f_z[k] = c ? -o.f.z : 0.0;
  out.fx[q] = o.f.x; out.fy[q] = o.f.y; out.fz[q] = o.f.z;
  out.tx[q] = o.ta.x; out.ty[q] = o.ta.y; out.tz[q] = o.ta.z;
  return c ? blk.U[q] / ra : 0.0;
}

// Stage 3 of the 3D vectorised step for the wall contacts [k0, k1) (those of a range's grains,
// CSR by grain): per block, the contacts' data copied (WallBlock), the law of every contact in a
// loop without branches, then each touching contact's force and torque added to its grain's
// sums in contact order: the additions of wall_contact, in its order, to the bit. Without
// kFriction (every wall frictionless: WallArrays::frictionless) the law skips the tangential
// spring, which eq. 4 holds at zero: the same values but for the signs of zeros.
template <bool kRolling, bool kTwisting, RollingLaw kLaw, bool kFriction>
void spatial_wall_pass(const StepParams prm, const GrainArrays g, const WallArrays W,
                       std::size_t k0, std::size_t k1, StepSums& sums) {
  LawParams lp = prm.law;
  // eq. 6's radius as a constant (a flag read in the loop keeps it from vectorising): the wall
  // acts as a grain of the grain's radius, so both forms give R (0.5 (R + R) = R exactly)
  lp.rolling_min_radius = false;
  const double dt = prm.dt;
  double mo = sums.overlap;
  alignas(64) WallBlock blk;
  alignas(64) WallBlock::Out out;
  for (std::size_t kb = k0; kb < k1; kb += WallBlock::kSize) {
    const std::size_t nb = std::min(WallBlock::kSize, k1 - kb);
    blk.fill(nb, kb, g, W);
#pragma omp simd reduction(max : mo)
    for (std::size_t q = 0; q < nb; ++q)
      mo = std::max(mo, wall_pass_contact<kRolling, kTwisting, kLaw, kFriction>(lp, dt, W, blk, out,
                                                                                q, kb + q));
    for (std::size_t q = 0; q < nb; ++q) {
      if (blk.c[q] == 0) continue;
      const uint32_t i = W.g[kb + q];
      g.fx[i] = g.fx[i] - out.fx[q]; g.fy[i] = g.fy[i] - out.fy[q]; g.fz[i] = g.fz[i] - out.fz[q];
      g.tx[i] = g.tx[i] + out.tx[q]; g.ty[i] = g.ty[i] + out.ty[q]; g.tz[i] = g.tz[i] + out.tz[q];
    }
  }
  sums.overlap = mo;
}

// Stages 3-4 for the grains [g0, g1) of a range, after their sums of the pairs' forces and
// torques (stage 2b).
template <class V>
void walls_and_motion(const StepViews v, uint32_t g0, uint32_t g1, StepSums& sums) {
  const GrainArrays& g = v.g;
  const WallArrays& W = v.w;
  StepSums acc = sums;
  if constexpr (V::kVec) {
    constexpr bool kPlanar = V::kPlanar;
    if constexpr (kPlanar) {
      for (uint32_t k = W.off[g0]; k < W.off[g1]; ++k) {
        const uint32_t i = W.g[k];
        Vec3 f = {g.fx[i], g.fy[i], 0.0}, t = {0.0, 0.0, g.tz[i]};
        wall_contact<V>(v, k, i, f, t, acc);
        g.fx[i] = f.x; g.fy[i] = f.y; g.tz[i] = t.z;
      }
    } else {
      // the twisting moment and the walls' friction as the model chose them (template
      // parameters of the loop)
      constexpr bool kR = V::kRolling;
      constexpr RollingLaw kL = V::kLaw;
      auto pass = kR && v.prm.law.twisting
                      ? (W.frictionless ? &spatial_wall_pass<kR, kR, kL, false>
                                        : &spatial_wall_pass<kR, kR, kL, true>)
                      : (W.frictionless ? &spatial_wall_pass<kR, false, kL, false>
                                        : &spatial_wall_pass<kR, false, kL, true>);
      pass(v.prm, g, W, W.off[g0], W.off[g1], acc);
    }
    // the attached grains of the range take their wall's velocity
    for (const uint32_t* a = std::lower_bound(g.attached, g.attached + g.n_attached, g0);
         a != g.attached + g.n_attached && *a < g1; ++a) {
      const int w = g.attached_wall[*a];
      g.vx[*a] = W.vx[w]; g.vy[*a] = W.vy[w]; g.wz[*a] = 0;
      if (!kPlanar) { g.vz[*a] = W.vz[w]; g.wx[*a] = g.wy[*a] = 0; }
    }
    if constexpr (kPlanar) planar_integrate<V::kDamping>(v.prm, g, g0, g1, acc);
    else spatial_integrate<V::kDamping>(v.prm, g, g0, g1, acc);
  } else {
    for (uint32_t i = g0; i < g1; ++i) {
      Vec3 f = {g.fx[i], g.fy[i], 0.0}, t = {0.0, 0.0, g.tz[i]};
      if (!V::kPlanar) { f.z = g.fz[i]; t.x = g.tx[i]; t.y = g.ty[i]; }
      for (uint32_t k = W.off[i]; k < W.off[i + 1]; ++k) wall_contact<V>(v, k, i, f, t, acc);
      grain_motion<V>(v, i, f, t, acc);
    }
  }
  sums = acc;
}

}  // namespace dem
