// model.cc: building and checking the immutable model; sizing the state.
#include "core/model.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/state.h"

namespace dem {

int add_sphere(Model& m, double r, uint8_t blocked, int attached_wall) {
  const double kPi = 3.14159265358979323846;
  const double mass = m.material.density * 4.0 / 3.0 * kPi * r * r * r;  // solid sphere [kg]
  m.radius.push_back(r);
  m.mass.push_back(mass);
  m.inertia.push_back(0.4 * mass * r * r);  // I = 2/5 m R^2 (solid sphere)
  m.blocked.push_back(blocked);
  m.attached_wall.push_back(attached_wall);
  return static_cast<int>(m.radius.size()) - 1;
}

std::string finalize_model(Model& m) {
  std::ostringstream err;
  const std::size_t n = m.size();
  if (m.mass.size() != n || m.inertia.size() != n || m.blocked.size() != n ||
      m.attached_wall.size() != n)
    return "model: per-particle arrays differ in length";
  const Material& mat = m.material;
  if (!(mat.E_c > 0) || !std::isfinite(mat.E_c)) err << "material.E_c must be > 0 Pa; ";
  if (!(mat.nu_c > 0) || !std::isfinite(mat.nu_c)) err << "material.nu_c must be > 0; ";
  if (!(mat.friction_deg >= 0 && mat.friction_deg < 90))
    err << "material.friction_deg must be in [0, 90); ";
  if (!(mat.beta >= 0) || !std::isfinite(mat.beta)) err << "material.beta must be >= 0; ";
  if (!(mat.eta >= 0) || !std::isfinite(mat.eta)) err << "material.eta must be >= 0; ";
  if (!(mat.density > 0) || !std::isfinite(mat.density)) err << "material.density must be > 0; ";
  const Numerics& num = m.numerics;
  if (!(num.damping >= 0 && num.damping < 1)) err << "numerics.damping must be in [0, 1); ";
  if (!(num.dt >= 0) || !std::isfinite(num.dt)) err << "numerics.dt must be >= 0 s; ";
  if (!(num.dt_safety > 0 && num.dt_safety <= 1)) err << "numerics.dt_safety must be in (0, 1]; ";
  if (!(num.mass_scaling >= 1) || !std::isfinite(num.mass_scaling))
    err << "numerics.mass_scaling must be >= 1; ";
  if (num.threads < 1) err << "numerics.threads must be >= 1; ";
  for (int k = 0; k < 3; ++k)
    if (!(m.domain_hi[k] > m.domain_lo[k])) err << "domain must have positive extent on axis " << k << "; ";
  const double kDeg = 3.14159265358979323846 / 180.0;
  m.tan_mu = std::tan(mat.friction_deg * kDeg);
  m.wall_tan_mu.assign(m.walls.size(), 0.0);
  for (std::size_t w = 0; w < m.walls.size(); ++w) {
    Wall& wl = m.walls[w];
    double nn = std::sqrt(wl.normal[0] * wl.normal[0] + wl.normal[1] * wl.normal[1] +
                          wl.normal[2] * wl.normal[2]);
    if (!(nn > 0)) { err << "wall " << w << " has a zero normal; "; continue; }
    for (double& c : wl.normal) c /= nn;
    if (wl.surface == WallSurface::kNoSlip) {
      m.wall_tan_mu[w] = std::numeric_limits<double>::infinity();
    } else {
      if (!(wl.friction_deg >= 0 && wl.friction_deg < 90))
        err << "wall " << w << " friction_deg must be in [0, 90); ";
      m.wall_tan_mu[w] = std::tan(wl.friction_deg * kDeg);
    }
  }
  m.walls_frictionless = std::all_of(m.wall_tan_mu.begin(), m.wall_tan_mu.end(),
                                     [](double t) { return t == 0; });
  m.inv_mass.assign(n, 0.0);
  m.inv_inertia.assign(n, 0.0);
  m.attached_grains.clear();
  m.r_min = n ? std::numeric_limits<double>::infinity() : 0;
  m.r_max = 0;
  double rsum = 0;
  bool planar = n > 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(m.radius[i] > 0) || !std::isfinite(m.radius[i])) {
      err << "particle " << i << " radius must be > 0 m; ";
      break;
    }
    if (m.attached_wall[i] >= static_cast<int>(m.walls.size())) {
      err << "particle " << i << " attached to a missing wall; ";
      break;
    }
    m.r_min = std::min(m.r_min, m.radius[i]);
    m.r_max = std::max(m.r_max, m.radius[i]);
    rsum += m.radius[i];
    const bool attached = m.attached_wall[i] >= 0;
    if (attached) m.attached_grains.push_back(static_cast<uint32_t>(i));
    if (!attached) {
      m.inv_mass[i] = 1.0 / (num.mass_scaling * m.mass[i]);
      m.inv_inertia[i] = 1.0 / (num.mass_scaling * m.inertia[i]);
    }
    if (!attached && (m.blocked[i] & kDofPlanar) != kDofPlanar) planar = false;
  }
  for (const Wall& wl : m.walls)
    if (std::abs(wl.normal[2]) > 1e-12) planar = false;
  if (planar && m.gravity[2] != 0) planar = false;
  m.planar = planar;
  if (!(num.contact_damping >= 0 && num.contact_damping < 1))
    err << "numerics.contact_damping must be in [0, 1); ";
  else if (num.contact_damping > 0 && !planar)
    err << "numerics.contact_damping needs the one-grain layer's planar step (a 3D model has no "
           "dashpot); ";
  m.r_mean = n ? rsum / n : 0;
  static std::atomic<uint64_t> next_id{1};
  m.id = next_id++;
  return err.str();
}

void init_state(const Model& m, State& s) {
  const std::size_t n = m.size();
  for (auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz, &s.qx, &s.qy, &s.qz,
                  &s.rot_z, &s.fx, &s.fy, &s.fz, &s.tx, &s.ty, &s.tz, &s.x_ref, &s.y_ref,
                  &s.z_ref})
    v->assign(n, 0.0);
  s.qw.assign(n, 1.0);
  const std::size_t w = m.walls.size();
  for (auto* v : {&s.wall_dx, &s.wall_dy, &s.wall_dz, &s.wall_vx, &s.wall_vy, &s.wall_vz,
                  &s.wall_fx, &s.wall_fy, &s.wall_fz, &s.wall_ref})
    v->assign(w, 0.0);
  s.time = 0;
  s.step = 0;
  s.rebuilds = 0;
  s.pairs = PairList{};
  s.wall_pairs = WallPairList{};
  s.max_disp2 = std::numeric_limits<double>::infinity();  // forces a build on the first step
}

}  // namespace dem
