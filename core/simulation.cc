// simulation.cc: the time step, specialised at compile time for the features a model uses.
#include "core/simulation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/contact_law.h"
#include "core/neighbor_list.h"

namespace dem {
namespace {

bool g_force_general = false;

LawParams law_params(const Model& m) {
  LawParams p;
  p.E_c = m.material.E_c;
  p.nu_c = m.material.nu_c;
  p.tan_mu = m.tan_mu;
  p.beta = m.material.beta;
  p.eta = m.material.eta;
  p.rolling_min_radius = m.numerics.rolling_limit_radius == RollingLimitRadius::kMin;
  p.twisting = m.numerics.twisting;
  return p;
}

constexpr uint32_t kJBit = 0x80000000u;

// Cundall local non-viscous damping (eq. 7) applied to one acceleration component a, with the
// velocity at the current time estimated as v(t) = v(t - dt/2) + a dt/2 (YADE NewtonIntegrator).
// F_damped = F - alpha sgn(v) |F| = F (1 - alpha sgn(F v)).
inline double damp(double a, double v_half, double dt, double alpha) {
  const double v = v_half + 0.5 * dt * a;
  const double fv = a * v;
  const double sgn = static_cast<double>((fv > 0) - (fv < 0));
  return a * (1.0 - alpha * sgn);
}

// Leapfrog update of one translational or rotational component (blocked components keep their
// prescribed velocity).
template <bool kDamping>
inline void advance(double& v, double a, double dt, double alpha, bool blocked) {
  if (blocked) return;
  if (kDamping) a = damp(a, v, dt, alpha);
  v += dt * a;
}

// kSerial (one thread): the pair loop adds each pair's force straight into the grains'
// accumulators instead of storing it for the per-grain gather. Both add the contributions of a
// grain in increasing pair index, so the two paths give bitwise the same sums.
template <bool kPlanar, bool kRolling, bool kDamping, bool kSerial>
void step_impl(const Model& m, State& s) {
  if (neighbor_lists_stale(m, s)) rebuild_neighbor_lists(m, s);
  // missing (a restored state), or made for another model (a state stepped by another model,
  // or a material changed after finalize_model)
  const PairList& pc = s.pairs;
  if (pc.kn.size() != pc.size() || pc.kn_model != m.id || pc.kn_E_c != m.material.E_c)
    fill_pair_constants(m, s);
  const LawParams lp = law_params(m);
  const double dt = s.dt;
  const double alpha = m.numerics.damping;
  const int threads = m.numerics.threads;
  const std::size_t n = m.size();
  PairList& P = s.pairs;
  WallPairList& WP = s.wall_pairs;
  const std::size_t np = P.size();
  const double gx = m.gravity[0], gy = m.gravity[1], gz = m.gravity[2];
  double maxov = 0;
  int64_t ncont = 0;
  double maxd2 = 0;
  if (kSerial) {
    std::fill(s.fx.begin(), s.fx.end(), 0.0);
    std::fill(s.fy.begin(), s.fy.end(), 0.0);
    std::fill(s.tz.begin(), s.tz.end(), 0.0);
    if (!kPlanar) {
      std::fill(s.fz.begin(), s.fz.end(), 0.0);
      std::fill(s.tx.begin(), s.tx.end(), 0.0);
      std::fill(s.ty.begin(), s.ty.end(), 0.0);
    }
  }

#pragma omp parallel num_threads(threads) if (!kSerial && threads > 1)
  {
    // stage 2: grain-grain contact law, each pair computed once, result stored on the pair
#pragma omp for schedule(static) reduction(max : maxov) reduction(+ : ncont)
    for (std::size_t k = 0; k < np; ++k) {
      const uint32_t a = P.i[k], b = P.j[k];
      const double ra = m.radius[a], rb = m.radius[b];
      const double dx = s.x[b] - s.x[a], dy = s.y[b] - s.y[a];
      const double dz = kPlanar ? 0.0 : s.z[b] - s.z[a];
      const double d2 = dx * dx + dy * dy + dz * dz;
      const double rs = ra + rb;
      if (d2 >= rs * rs) {  // separated: no force, history lost (no tension, eq. 1)
        // fn == 0 means the pair was already apart (its history is zero): nothing to reset
        if (P.fn[k] == 0) continue;
        P.fs_x[k] = P.fs_y[k] = P.fs_z[k] = 0;
        P.m_x[k] = P.m_y[k] = P.m_z[k] = P.m_tw[k] = 0;
        P.n_x[k] = P.n_y[k] = P.n_z[k] = 0;
        P.f_x[k] = P.f_y[k] = P.f_z[k] = P.fn[k] = 0;
        if (!kSerial) P.ti_x[k] = P.ti_y[k] = P.ti_z[k] = P.tj_x[k] = P.tj_y[k] = P.tj_z[k] = 0;
        continue;
      }
      const double d = std::sqrt(d2);
      const double inv = 1.0 / d;
      const double U = rs - d;
      const double ov = U * P.inv_rmin[k];
      maxov = std::max(maxov, ov);
      ++ncont;
      if (kPlanar) {
        double fx, fy, ta, tb;
        P.fn[k] = planar_contact_kn<kRolling>(lp, lp.tan_mu, P.kn[k], dx * inv, dy * inv, U, ra,
                                              rb, s.vx[b] - s.vx[a], s.vy[b] - s.vy[a], s.wz[a],
                                              s.wz[b], dt, P.fs_x[k], P.m_z[k], fx, fy, ta, tb);
        P.f_x[k] = fx; P.f_y[k] = fy;
        if (kSerial) {
          s.fx[a] -= fx; s.fy[a] -= fy; s.tz[a] += ta;
          s.fx[b] += fx; s.fy[b] += fy; s.tz[b] += tb;
        } else {
          P.ti_z[k] = ta; P.tj_z[k] = tb;
        }
      } else {
        const double nv[3] = {dx * inv, dy * inv, dz * inv};
        const double dv[3] = {s.vx[b] - s.vx[a], s.vy[b] - s.vy[a], s.vz[b] - s.vz[a]};
        const double wa[3] = {s.wx[a], s.wy[a], s.wz[a]}, wb[3] = {s.wx[b], s.wy[b], s.wz[b]};
        double fs[3] = {P.fs_x[k], P.fs_y[k], P.fs_z[k]}, mb[3] = {P.m_x[k], P.m_y[k], P.m_z[k]};
        double npv[3] = {P.n_x[k], P.n_y[k], P.n_z[k]};
        double f[3], ta[3], tb[3];
        P.fn[k] = spatial_contact<kRolling>(lp, lp.tan_mu, nv, U, ra, rb, dv, wa, wb, dt, fs, mb,
                                            P.m_tw[k], npv, f, ta, tb);
        P.fs_x[k] = fs[0]; P.fs_y[k] = fs[1]; P.fs_z[k] = fs[2];
        P.m_x[k] = mb[0]; P.m_y[k] = mb[1]; P.m_z[k] = mb[2];
        P.n_x[k] = npv[0]; P.n_y[k] = npv[1]; P.n_z[k] = npv[2];
        P.f_x[k] = f[0]; P.f_y[k] = f[1]; P.f_z[k] = f[2];
        if (kSerial) {
          s.fx[a] -= f[0]; s.fy[a] -= f[1]; s.fz[a] -= f[2];
          s.tx[a] += ta[0]; s.ty[a] += ta[1]; s.tz[a] += ta[2];
          s.fx[b] += f[0]; s.fy[b] += f[1]; s.fz[b] += f[2];
          s.tx[b] += tb[0]; s.ty[b] += tb[1]; s.tz[b] += tb[2];
        } else {
          P.ti_x[k] = ta[0]; P.ti_y[k] = ta[1]; P.ti_z[k] = ta[2];
          P.tj_x[k] = tb[0]; P.tj_y[k] = tb[1]; P.tj_z[k] = tb[2];
        }
      }
    }

    // stages 3-4: per grain, wall contacts, gather in a fixed order, integrate
#pragma omp for schedule(static) reduction(max : maxd2, maxov)
    for (std::size_t i = 0; i < n; ++i) {
      double fx = 0, fy = 0, fz = 0, tx = 0, ty = 0, tz = 0;
      if (kSerial) {
        fx = s.fx[i]; fy = s.fy[i]; tz = s.tz[i];
        if (!kPlanar) { fz = s.fz[i]; tx = s.tx[i]; ty = s.ty[i]; }
      }
      for (uint32_t e = P.inc_off[i]; !kSerial && e < P.inc_off[i + 1]; ++e) {
        const uint32_t code = P.inc[e];
        const uint32_t k = code & ~kJBit;
        if (code & kJBit) {
          fx += P.f_x[k]; fy += P.f_y[k];
          if (!kPlanar) { fz += P.f_z[k]; tx += P.tj_x[k]; ty += P.tj_y[k]; }
          tz += P.tj_z[k];
        } else {
          fx -= P.f_x[k]; fy -= P.f_y[k];
          if (!kPlanar) { fz -= P.f_z[k]; tx += P.ti_x[k]; ty += P.ti_y[k]; }
          tz += P.ti_z[k];
        }
      }
      // grain-wall contacts: the wall is grain "b" with the grain's radius, zero spin
      for (uint32_t k = WP.off[i]; k < WP.off[i + 1]; ++k) {
        const uint32_t w = WP.w[k];
        const Wall& wl = m.walls[w];
        const double ra = m.radius[i];
        const double dist = (s.x[i] - wl.point[0] - s.wall_dx[w]) * wl.normal[0] +
                            (s.y[i] - wl.point[1] - s.wall_dy[w]) * wl.normal[1] +
                            (kPlanar ? 0.0 : (s.z[i] - wl.point[2] - s.wall_dz[w]) * wl.normal[2]);
        bool inside = dist < ra;
        if (inside && wl.extent_axis >= 0) {
          const double c = wl.extent_axis == 0 ? s.x[i] - s.wall_dx[w]
                         : wl.extent_axis == 1 ? s.y[i] - s.wall_dy[w] : s.z[i] - s.wall_dz[w];
          inside = c >= wl.extent_lo && c <= wl.extent_hi;
        }
        if (!inside) {
          if (WP.fn[k] == 0) continue;  // already apart: history is zero
          WP.fs_x[k] = WP.fs_y[k] = WP.fs_z[k] = 0;
          WP.m_x[k] = WP.m_y[k] = WP.m_z[k] = WP.m_tw[k] = 0;
          WP.n_x[k] = WP.n_y[k] = WP.n_z[k] = 0;
          WP.f_x[k] = WP.f_y[k] = WP.f_z[k] = WP.fn[k] = 0;
          continue;
        }
        const double U = ra - dist;
        maxov = std::max(maxov, U / ra);
        const double tmu = m.wall_tan_mu[w];
        if (kPlanar) {
          double bx, by, ta, tb;
          WP.fn[k] = planar_contact_kn<kRolling>(lp, tmu, lp.E_c * ra, -wl.normal[0], -wl.normal[1], U, ra, ra,
                                              s.wall_vx[w] - s.vx[i], s.wall_vy[w] - s.vy[i],
                                              s.wz[i], 0.0, dt, WP.fs_x[k], WP.m_z[k], bx, by, ta, tb);
          WP.f_x[k] = -bx; WP.f_y[k] = -by;
          fx -= bx; fy -= by; tz += ta;
        } else {
          const double nv[3] = {-wl.normal[0], -wl.normal[1], -wl.normal[2]};
          const double dv[3] = {s.wall_vx[w] - s.vx[i], s.wall_vy[w] - s.vy[i], s.wall_vz[w] - s.vz[i]};
          const double wa[3] = {s.wx[i], s.wy[i], s.wz[i]}, wb[3] = {0, 0, 0};
          double fs[3] = {WP.fs_x[k], WP.fs_y[k], WP.fs_z[k]}, mb[3] = {WP.m_x[k], WP.m_y[k], WP.m_z[k]};
          double npv[3] = {WP.n_x[k], WP.n_y[k], WP.n_z[k]};
          double f[3], ta[3], tb[3];
          WP.fn[k] = spatial_contact<kRolling>(lp, tmu, nv, U, ra, ra, dv, wa, wb, dt, fs, mb,
                                               WP.m_tw[k], npv, f, ta, tb);
          WP.fs_x[k] = fs[0]; WP.fs_y[k] = fs[1]; WP.fs_z[k] = fs[2];
          WP.m_x[k] = mb[0]; WP.m_y[k] = mb[1]; WP.m_z[k] = mb[2];
          WP.n_x[k] = npv[0]; WP.n_y[k] = npv[1]; WP.n_z[k] = npv[2];
          WP.f_x[k] = -f[0]; WP.f_y[k] = -f[1]; WP.f_z[k] = -f[2];
          fx -= f[0]; fy -= f[1]; fz -= f[2];
          tx += ta[0]; ty += ta[1]; tz += ta[2];
        }
      }
      const int aw = m.attached_wall[i];
      if (aw >= 0) {  // rides rigidly on its wall: contact force recorded, motion prescribed
        s.fx[i] = fx; s.fy[i] = fy; s.fz[i] = fz; s.tx[i] = tx; s.ty[i] = ty; s.tz[i] = tz;
        s.vx[i] = s.wall_vx[aw]; s.vy[i] = s.wall_vy[aw]; s.vz[i] = s.wall_vz[aw];
        s.wx[i] = s.wy[i] = s.wz[i] = 0;
      } else {
        const double mass = m.mass[i];
        fx += mass * gx; fy += mass * gy; fz += mass * gz;
        s.fx[i] = fx; s.fy[i] = fy; s.tz[i] = tz;
        if (!kPlanar) { s.fz[i] = fz; s.tx[i] = tx; s.ty[i] = ty; }  // planar: they stay 0
        const double im = m.inv_mass[i], ii = m.inv_inertia[i];
        const uint8_t bl = m.blocked[i];
        advance<kDamping>(s.vx[i], fx * im, dt, alpha, bl & kDofX);
        advance<kDamping>(s.vy[i], fy * im, dt, alpha, bl & kDofY);
        advance<kDamping>(s.wz[i], tz * ii, dt, alpha, bl & kDofRZ);
        if (!kPlanar) {
          advance<kDamping>(s.vz[i], fz * im, dt, alpha, bl & kDofZ);
          advance<kDamping>(s.wx[i], tx * ii, dt, alpha, bl & kDofRX);
          advance<kDamping>(s.wy[i], ty * ii, dt, alpha, bl & kDofRY);
        }
      }
      // positions to t + dt
      s.x[i] += dt * s.vx[i];
      s.y[i] += dt * s.vy[i];
      if (!kPlanar) {
        s.z[i] += dt * s.vz[i];
        // orientation: q <- exp(w dt / 2) q (exact rotation by the angle |w| dt), renormalised
        const double ox = s.wx[i] * dt, oy = s.wy[i] * dt, oz = s.wz[i] * dt;
        const double ang = std::sqrt(ox * ox + oy * oy + oz * oz);
        if (ang > 0) {
          const double h = 0.5 * ang, sn = std::sin(h) / ang, cs = std::cos(h);
          const double ex = ox * sn, ey = oy * sn, ez = oz * sn;
          const double qw = s.qw[i], qx = s.qx[i], qy = s.qy[i], qz = s.qz[i];
          double rw = cs * qw - ex * qx - ey * qy - ez * qz;
          double rx = cs * qx + ex * qw + ey * qz - ez * qy;
          double ry = cs * qy - ex * qz + ey * qw + ez * qx;
          double rz = cs * qz + ex * qy - ey * qx + ez * qw;
          const double nq = 1.0 / std::sqrt(rw * rw + rx * rx + ry * ry + rz * rz);
          s.qw[i] = rw * nq; s.qx[i] = rx * nq; s.qy[i] = ry * nq; s.qz[i] = rz * nq;
        }
      }
      s.rot_z[i] += dt * s.wz[i];  // accumulated in-plane rotation, not wrapped
      const double ex = s.x[i] - s.x_ref[i], ey = s.y[i] - s.y_ref[i];
      const double ez = kPlanar ? 0.0 : s.z[i] - s.z_ref[i];
      maxd2 = std::max(maxd2, ex * ex + ey * ey + ez * ez);
    }
  }

  // stage 5: wall resultants (serial, fixed order) and wall motion
  const std::size_t nw = m.walls.size();
  for (std::size_t w = 0; w < nw; ++w) s.wall_fx[w] = s.wall_fy[w] = s.wall_fz[w] = 0;
  for (std::size_t k = 0; k < WP.size(); ++k) {
    const uint32_t w = WP.w[k];
    s.wall_fx[w] -= WP.f_x[k]; s.wall_fy[w] -= WP.f_y[k]; s.wall_fz[w] -= WP.f_z[k];
  }
  for (uint32_t i : m.attached_grains) {
    const int w = m.attached_wall[i];
    s.wall_fx[w] += s.fx[i]; s.wall_fy[w] += s.fy[i]; s.wall_fz[w] += s.fz[i];
  }
  for (std::size_t w = 0; w < nw; ++w) {
    s.wall_dx[w] += dt * s.wall_vx[w];
    s.wall_dy[w] += dt * s.wall_vy[w];
    s.wall_dz[w] += dt * s.wall_vz[w];
  }
  s.max_disp2 = std::max(s.max_disp2, maxd2);
  s.max_overlap_ratio = maxov;
  s.contacts = ncont;
  s.time += dt;
  ++s.step;
}

using StepFn = void (*)(const Model&, State&);

StepFn select(const Model& m, const char** name) {
  const bool planar = m.planar && !g_force_general;
  const bool rolling = m.numerics.rolling;
  const bool damping = m.numerics.damping > 0;
  const bool serial = m.numerics.threads <= 1;
#define DEM_SEL(P, R, D, NAME)                                                  \
  if (planar == P && rolling == R && damping == D) {                            \
    if (name) *name = NAME;                                                     \
    return serial ? &step_impl<P, R, D, true> : &step_impl<P, R, D, false>;     \
  }
  DEM_SEL(true, true, true, "planar+rolling+damping")
  DEM_SEL(true, true, false, "planar+rolling")
  DEM_SEL(true, false, true, "planar+damping")
  DEM_SEL(true, false, false, "planar")
  DEM_SEL(false, true, true, "3d+rolling+damping")
  DEM_SEL(false, true, false, "3d+rolling")
  DEM_SEL(false, false, true, "3d+damping")
  DEM_SEL(false, false, false, "3d")
#undef DEM_SEL
  return nullptr;
}

// Deterministic sum over grains: fixed chunks summed in order (independent of threads).
template <class F>
double chunked_sum(std::size_t n, F f) {
  constexpr std::size_t kChunk = 1024;
  double total = 0;
  for (std::size_t c = 0; c < n; c += kChunk) {
    double part = 0;
    const std::size_t e = std::min(n, c + kChunk);
    for (std::size_t i = c; i < e; ++i) part += f(i);
    total += part;
  }
  return total;
}

}  // namespace

void step(const Model& m, State& s) { select(m, nullptr)(m, s); }

std::string step_variant(const Model& m) {
  const char* name = "";
  select(m, &name);
  return name;
}

void set_force_general_kernel(bool on) { g_force_general = on; }

double pwave_dt(const Model& m) {
  // P-wave estimate (YADE PWaveTimeStep): the time for an elastic wave to cross the smallest grain
  // with the inertial density rho x mass_scaling
  return m.r_min / std::sqrt(m.material.E_c / (m.material.density * m.numerics.mass_scaling));
}

double stiffness_dt(const Model& m, const State& s) {
  // Per grain: translational sqrt(m / sum K_n) and rotational sqrt(I / sum (K_s R^2 + K_r))
  // over its current contacts (YADE GlobalStiffnessTimeStepper, without the factor 2 of the
  // leapfrog stability limit 2/omega, which is left as margin).
  const std::size_t n = m.size();
  if (n == 0) return std::numeric_limits<double>::infinity();
  std::vector<double> kt(n, 0.0), kr(n, 0.0);
  const Material& mt = m.material;
  const PairList& P = s.pairs;
  for (std::size_t k = 0; k < P.size(); ++k) {
    if (P.fn[k] <= 0) continue;
    const uint32_t a = P.i[k], b = P.j[k];
    const double ra = m.radius[a], rb = m.radius[b];
    const double kn = mt.E_c * 2 * ra * rb / (ra + rb), ks = mt.nu_c * kn;
    const double krr = m.numerics.rolling ? mt.beta * ks * ra * rb : 0.0;
    kt[a] += kn; kt[b] += kn;
    kr[a] += ks * ra * ra + krr; kr[b] += ks * rb * rb + krr;
  }
  const WallPairList& W = s.wall_pairs;
  for (std::size_t k = 0; k < W.size(); ++k) {
    if (W.fn[k] <= 0) continue;
    const uint32_t a = W.g[k];
    const double ra = m.radius[a], kn = mt.E_c * ra, ks = mt.nu_c * kn;
    kt[a] += kn;
    kr[a] += ks * ra * ra + (m.numerics.rolling ? mt.beta * ks * ra * ra : 0.0);
  }
  double dt = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (m.inv_mass[i] == 0) continue;
    if (kt[i] > 0) dt = std::min(dt, std::sqrt(m.mass[i] / kt[i]));
    if (kr[i] > 0) dt = std::min(dt, std::sqrt(m.inertia[i] / kr[i]));
  }
  return dt * std::sqrt(m.numerics.mass_scaling);  // inertial masses are mass_scaling x m
}

double stable_dt(const Model& m, const State& s) { return std::min(pwave_dt(m), stiffness_dt(m, s)); }

void choose_time_step(const Model& m, State& s) {
  s.dt = m.numerics.dt > 0 ? m.numerics.dt : m.numerics.dt_safety * stable_dt(m, s);
}

double kinetic_energy(const Model& m, const State& s) {
  return chunked_sum(m.size(), [&](std::size_t i) {
    if (m.inv_mass[i] == 0) return 0.0;
    const double v2 = s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i];
    const double w2 = s.wx[i] * s.wx[i] + s.wy[i] * s.wy[i] + s.wz[i] * s.wz[i];
    return 0.5 * m.mass[i] * v2 + 0.5 * m.inertia[i] * w2;
  }) * m.numerics.mass_scaling;  // inertial masses: the energy the integrator conserves
}

double elastic_energy(const Model& m, const State& s) {
  const Material& mt = m.material;
  auto spring = [&](double ra, double rb, double fn, double fs2, double m2) {
    const double kn = mt.E_c * 2 * ra * rb / (ra + rb), ks = mt.nu_c * kn, kr = mt.beta * ks * ra * rb;
    double e = 0.5 * fn * fn / kn + 0.5 * fs2 / ks;
    if (kr > 0) e += 0.5 * m2 / kr;
    return e;
  };
  const PairList& P = s.pairs;
  double e = chunked_sum(P.size(), [&](std::size_t k) {
    if (P.fn[k] <= 0) return 0.0;
    const double fs2 = P.fs_x[k] * P.fs_x[k] + P.fs_y[k] * P.fs_y[k] + P.fs_z[k] * P.fs_z[k];
    const double m2 = P.m_x[k] * P.m_x[k] + P.m_y[k] * P.m_y[k] + P.m_z[k] * P.m_z[k] + P.m_tw[k] * P.m_tw[k];
    return spring(m.radius[P.i[k]], m.radius[P.j[k]], P.fn[k], fs2, m2);
  });
  const WallPairList& W = s.wall_pairs;
  e += chunked_sum(W.size(), [&](std::size_t k) {
    if (W.fn[k] <= 0) return 0.0;
    const double r = m.radius[W.g[k]];
    const double fs2 = W.fs_x[k] * W.fs_x[k] + W.fs_y[k] * W.fs_y[k] + W.fs_z[k] * W.fs_z[k];
    const double m2 = W.m_x[k] * W.m_x[k] + W.m_y[k] * W.m_y[k] + W.m_z[k] * W.m_z[k] + W.m_tw[k] * W.m_tw[k];
    return spring(r, r, W.fn[k], fs2, m2);
  });
  return e;
}

double gravity_energy(const Model& m, const State& s) {
  return chunked_sum(m.size(), [&](std::size_t i) {
    if (m.inv_mass[i] == 0) return 0.0;
    return -m.mass[i] * (m.gravity[0] * s.x[i] + m.gravity[1] * s.y[i] + m.gravity[2] * s.z[i]);
  });
}

double unbalanced_force(const Model& m, const State& s) {
  // YADE's unbalancedForce: mean resultant force on free grains over mean contact force
  std::size_t nfree = 0;
  const double fsum = chunked_sum(m.size(), [&](std::size_t i) {
    if (m.inv_mass[i] == 0) return 0.0;
    ++nfree;
    return std::sqrt(s.fx[i] * s.fx[i] + s.fy[i] * s.fy[i] + s.fz[i] * s.fz[i]);
  });
  std::size_t nc = 0;
  const PairList& P = s.pairs;
  double csum = chunked_sum(P.size(), [&](std::size_t k) {
    if (P.fn[k] <= 0) return 0.0;
    ++nc;
    return std::sqrt(P.f_x[k] * P.f_x[k] + P.f_y[k] * P.f_y[k] + P.f_z[k] * P.f_z[k]);
  });
  const WallPairList& W = s.wall_pairs;
  csum += chunked_sum(W.size(), [&](std::size_t k) {
    if (W.fn[k] <= 0) return 0.0;
    ++nc;
    return std::sqrt(W.f_x[k] * W.f_x[k] + W.f_y[k] * W.f_y[k] + W.f_z[k] * W.f_z[k]);
  });
  if (nfree == 0) return 0;
  if (nc == 0 || csum <= 0) return std::numeric_limits<double>::infinity();
  return (fsum / nfree) / (csum / nc);
}

uint64_t state_hash(const State& s) {
  uint64_t h = 1469598103934665603ull;
  auto mix = [&](const std::vector<double>& v) {
    const unsigned char* p = reinterpret_cast<const unsigned char*>(v.data());
    for (std::size_t b = 0; b < v.size() * sizeof(double); ++b) {
      h ^= p[b];
      h *= 1099511628211ull;
    }
  };
  for (const auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz, &s.rot_z,
                        &s.pairs.fs_x, &s.pairs.fs_y, &s.pairs.fs_z, &s.pairs.m_x, &s.pairs.m_y,
                        &s.pairs.m_z})
    mix(*v);
  return h;
}

}  // namespace dem
