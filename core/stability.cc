// stability.cc: the guard's checks, each O(N) over flat arrays.
#include "core/stability.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/simulation.h"

namespace dem {

std::string check_stability(const Model& m, const State& s, GuardState& g) {
  std::ostringstream os;
  auto advice = [&]() {
    // the estimate allocates and walks the contacts: computed only for the message
    const double dt_est = stable_dt(m, s);
    std::ostringstream a;
    a << "time step " << s.dt << " s";
    if (dt_est < 1e300) a << " (stable estimate " << dt_est << " s)";
    a << "; reduce numerics.dt or numerics.dt_safety, or check stiffness and velocities";
    return a.str();
  };
  const std::size_t n = m.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double v = s.x[i] + s.y[i] + s.z[i] + s.vx[i] + s.vy[i] + s.vz[i] + s.wx[i] + s.wy[i] + s.wz[i];
    if (!std::isfinite(v)) {
      os << "unstable at step " << s.step << ": non-finite position or velocity of grain " << i
         << "; " << advice();
      return os.str();
    }
    if (!std::isfinite(s.fx[i] + s.fy[i] + s.fz[i] + s.tx[i] + s.ty[i] + s.tz[i])) {
      os << "unstable at step " << s.step << ": non-finite force or torque on grain " << i
         << "; " << advice();
      return os.str();
    }
    // a grain crossing more than the smallest radius in one step tunnels through its
    // neighbours: the contact law no longer sees the collision (too large a time step for the
    // speed, or an energy blow-up already under way)
    const double v2 = s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i] + s.vz[i] * s.vz[i];
    if (m.inv_mass[i] > 0 && v2 * s.dt * s.dt > m.r_min * m.r_min) {
      os << "unstable at step " << s.step << ": grain " << i << " moves " << std::sqrt(v2) * s.dt
         << " m per step (speed " << std::sqrt(v2) << " m/s), more than the smallest radius "
         << m.r_min << " m; " << advice();
      return os.str();
    }
    if (s.x[i] < m.domain_lo[0] || s.x[i] > m.domain_hi[0] || s.y[i] < m.domain_lo[1] ||
        s.y[i] > m.domain_hi[1] || s.z[i] < m.domain_lo[2] || s.z[i] > m.domain_hi[2]) {
      os << "unstable at step " << s.step << ": grain " << i << " left the domain at ("
         << s.x[i] << ", " << s.y[i] << ", " << s.z[i] << ") m; " << advice();
      return os.str();
    }
  }
  for (std::size_t w = 0; w < m.walls.size(); ++w) {
    if (!std::isfinite(s.wall_fx[w] + s.wall_fy[w] + s.wall_fz[w] + s.wall_dx[w] + s.wall_dy[w] +
                       s.wall_dz[w])) {
      os << "unstable at step " << s.step << ": non-finite force on or position of wall " << w;
      if (!m.walls[w].name.empty()) os << " (" << m.walls[w].name << ")";
      os << "; " << advice();
      return os.str();
    }
  }
  if (!(s.max_overlap_ratio <= m.numerics.max_overlap_ratio)) {  // NaN counts as exceeded
    // find the worst pair for the message
    const PairList& P = s.pairs;
    double worst = 0;
    std::size_t wk = 0;
    for (std::size_t k = 0; k < P.size(); ++k) {
      if (P.fn[k] <= 0) continue;
      const double ra = m.radius[P.i[k]], rb = m.radius[P.j[k]];
      const double kn = m.material.E_c * 2 * ra * rb / (ra + rb);
      const double ov = P.fn[k] / kn / std::min(ra, rb);
      if (ov > worst) { worst = ov; wk = k; }
    }
    os << "unstable at step " << s.step << ": overlap " << s.max_overlap_ratio << " R";
    if (worst > 0) os << " between grains " << P.i[wk] << " and " << P.j[wk];
    else os << " at a wall";
    os << " exceeds numerics.max_overlap_ratio " << m.numerics.max_overlap_ratio << "; ";
    const bool prescribed = worst > 0 && (m.attached_wall[P.i[wk]] >= 0 || m.attached_wall[P.j[wk]] >= 0);
    if (prescribed || worst == 0)
      os << "a grain is being squeezed by a boundary with prescribed motion (check the boundary "
            "geometry and the wall velocity); ";
    os << advice();
    return os.str();
  }
  // kinetic energy growing without a source: allow the work gravity and moving walls can do
  const double ke = kinetic_energy(m, s);
  if (!std::isfinite(ke)) {
    os << "unstable at step " << s.step << ": kinetic energy is not finite; " << advice();
    return os.str();
  }
  double src = 0;
  double gnorm = std::sqrt(m.gravity[0] * m.gravity[0] + m.gravity[1] * m.gravity[1] + m.gravity[2] * m.gravity[2]);
  double wall_power = 0;
  for (std::size_t w = 0; w < m.walls.size(); ++w)
    wall_power += std::abs(s.wall_fx[w] * s.wall_vx[w] + s.wall_fy[w] * s.wall_vy[w] + s.wall_fz[w] * s.wall_vz[w]);
  double mv = 0;  // sum m |v|: bound of gravity power
  for (std::size_t i = 0; i < n; ++i)
    if (m.inv_mass[i] > 0) mv += m.mass[i] * (std::abs(s.vx[i]) + std::abs(s.vy[i]) + std::abs(s.vz[i]));
  src = (gnorm * mv + wall_power) * s.dt * m.numerics.guard_interval + g.external_work;
  g.external_work = 0;
  if (g.ke_prev >= 0) {
    const double growth = ke - g.ke_prev;
    // unexplained growth by more than 10x the sources and beyond a factor 2: count it
    if (growth > 10 * src + 1e-30 && ke > 2 * g.ke_prev && ke > 1e-12) ++g.growth_checks;
    else g.growth_checks = 0;
    if (g.growth_checks >= 3) {
      os << "unstable at step " << s.step << ": kinetic energy grew from " << g.ke_prev << " J to "
         << ke << " J over " << m.numerics.guard_interval << " steps without a source; " << advice();
      return os.str();
    }
  }
  // cumulative: with damping and no other source, kinetic energy can never exceed the energy
  // present at the first check plus the work the sources may have done since (small bursts that
  // never double between two checks are caught here)
  if (g.e_ref < 0) g.e_ref = ke + elastic_energy(m, s);
  g.work_budget += src;
  const double bound = 2.0 * (g.e_ref + g.work_budget) + 1e-12;
  if (ke > bound) {
    os << "unstable at step " << s.step << ": kinetic energy " << ke << " J exceeds twice the energy "
       << "available from the start and from gravity and the walls (" << 0.5 * bound << " J); " << advice();
    return os.str();
  }
  g.ke_prev = ke;
  return "";
}

}  // namespace dem
