// scene_earth_pressure.cc: building the seed scene.
#include "core/scene_earth_pressure.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/generate.h"

namespace dem {

namespace {
constexpr double kPi = 3.14159265358979323846;

}

std::string build_earth_pressure(const EarthPressureParams& p, EarthPressureScene* sc) {
  EarthPressureScene& S = *sc;
  S = EarthPressureScene{};
  S.h = p.height;
  S.d50 = p.d50;
  S.layer_depth = p.d50;
  Model m;
  m.material = p.material;
  m.numerics = p.numerics;
  m.gravity[0] = 0; m.gravity[1] = -9.81; m.gravity[2] = 0;
  const bool rough = p.boundary == Boundary::kRoughGrains;
  Wall bottom, wall, far;
  bottom.name = "bottom";
  bottom.normal[0] = 0; bottom.normal[1] = 1; bottom.normal[2] = 0;
  wall.name = "wall";
  wall.normal[0] = 1; wall.normal[1] = 0; wall.normal[2] = 0;
  // the wall plane is unbounded (grains heaved above h meet the plane, never fall behind it);
  // its rough grains stop at h
  far.name = "far";
  far.point[0] = p.length;
  far.normal[0] = -1; far.normal[1] = 0; far.normal[2] = 0;
  far.friction_deg = 0;  // the far end is smooth: it stands for the rest of an infinite backfill
  const WallSurface surf = p.boundary == Boundary::kNoSlip ? WallSurface::kNoSlip : WallSurface::kFrictional;
  bottom.surface = wall.surface = surf;
  bottom.friction_deg = wall.friction_deg = p.wall_friction_deg;
  m.walls = {bottom, wall, far};
  const double depth = p.side_walls_depth;
  if (depth > 0) {
    // the layer as a slab of 3D spheres between two smooth planes (the paper's "specimen depth
    // equal to the sphere size" read as walls; the planar layer is the default)
    if (depth < 1.5 * p.d50 * (1 - 1e-12)) return "side_walls_depth must be at least the largest diameter 1.5 d50";
    // the wall's grains (a column of d50 at z = 0 and columns of at most d50 / 2 against the side
    // walls) leave no gap across at most 2 d50
    if (depth > 2 * p.d50 * (1 + 1e-12)) return "side_walls_depth must be at most 2 d50";
    if (p.boundary == Boundary::kRoughGrains && p.bottom_grain_diameter * p.d50 > depth * (1 + 1e-12))
      return "bottom_grain_diameter must be at most the depth between the side walls";
    Wall front, back;
    front.name = "front";
    front.point[2] = -0.5 * depth;
    front.normal[0] = 0; front.normal[1] = 0; front.normal[2] = 1;
    back.name = "back";
    back.point[2] = 0.5 * depth;
    back.normal[0] = 0; back.normal[1] = 0; back.normal[2] = -1;
    front.friction_deg = back.friction_deg = 0;
    m.walls.push_back(front);
    m.walls.push_back(back);
  }

  const double rb = 0.5 * p.d50;  // boundary grains: diameter d50
  S.x_inner = 0;
  S.y_inner = 0;
  // boundary grains (position, radius, wall they ride on), placed in the state below
  std::vector<double> bx, by, bz, br;
  std::vector<int> bw;
  auto boundary_grain = [&](double x, double y, double z, double r, int w) {
    bx.push_back(x); by.push_back(y); bz.push_back(z); br.push_back(r); bw.push_back(w);
  };
  if (rough) {
    // bottom row: touching fixed grains (attached to the bottom) of diameter db on y = 0. With
    // db = d50, K showed sharp spikes once per d50 of wall travel: a free grain caught in the
    // corner was dragged over each bump of the row and locked. Bumps of 0.5 d50 (the smallest
    // free grain) are small against every free grain, and leave no room under the wall's
    // lowest grain for a free grain to be trapped.
    const double db = p.bottom_grain_diameter * p.d50;
    const int nb = static_cast<int>(std::floor(p.length / db));
    // between side walls, rows of them across the depth (one at z = 0 in the planar layer)
    const int nzb = depth > 0 ? std::max(1, static_cast<int>(std::floor(depth / db + 1e-9))) : 1;
    for (int iz = 0; iz < nzb; ++iz) {
      const double z = nzb == 1 ? 0.0 : -0.5 * (depth - db) + iz * (depth - db) / (nzb - 1);
      for (int k = 0; k < nb; ++k) boundary_grain(0.5 * db + k * db, 0.5 * db, z, 0.5 * db, 0);
    }
    // wall column: grains of diameter d50 from above the bottom row to the wall top, riding with
    // the wall. The lowest wall grain clears the bottom row by clearance x d50, so the moving
    // wall never sweeps into the fixed bottom grains.
    const double y0 = db + p.wall_grain_clearance * p.d50 + rb;
    const int nw = static_cast<int>(std::floor((p.height - y0 + rb) / p.d50)) + 1;
    for (int k = 0; k < nw; ++k) boundary_grain(rb, y0 + k * p.d50, 0, rb, 1);
    // between side walls (1.5-2 d50 apart), columns of grains of diameter ds = min(db, d50 / 2)
    // beside it, against each side wall, so that no free grain slips between the column and a
    // side wall; they stay within x < d50, where no free grain starts
    if (depth > 0) {
      const double ds = std::min(db, 0.5 * p.d50);
      const double ys = db + p.wall_grain_clearance * p.d50 + 0.5 * ds;
      const int ns = static_cast<int>(std::floor((p.height - ys + 0.5 * ds) / ds)) + 1;
      for (int side = -1; side <= 1; side += 2)
        for (int k = 0; k < ns; ++k)
          boundary_grain(0.5 * ds, ys + k * ds, side * 0.5 * (depth - ds), 0.5 * ds, 1);
    }
    S.x_inner = p.d50;
    S.y_inner = db;
  }
  for (std::size_t k = 0; k < br.size(); ++k) add_sphere(m, br[k], kDofAll, bw[k]);
  const std::size_t nboundary = m.size();

  // free grains: given, or generated at random in a tall box above the bottom
  std::vector<double> gx, gy, gz, gr;
  if (!p.given_r.empty()) {
    gx = p.given_x; gy = p.given_y; gr = p.given_r;
    if (depth > 0) gz = p.given_z;  // empty: z = 0
    if (!gz.empty() && gz.size() != gr.size())
      return "packing: " + std::to_string(gz.size()) + " depths z for " + std::to_string(gr.size()) + " grains";
    for (std::size_t i = 0; i < gr.size(); ++i) {
      // centres inside the body (settled grains may nestle between the boundary grains)
      if (!(gx[i] > 0 && gx[i] < p.length && gy[i] > 0 && gr[i] > 0)) {
        std::ostringstream os;
        os << "packing: grain " << i << " at (" << gx[i] << ", " << gy[i] << ") m, r " << gr[i]
           << " m: its centre must lie inside the body (0, " << p.length << ") x (0, inf) m";
        return os.str();
      }
      // between the side walls, overlapping them by at most a tenth of the radius (a settled
      // grain presses on them)
      if (depth > 0 && i < gz.size() && !(std::abs(gz[i]) + 0.9 * gr[i] <= 0.5 * depth)) {
        std::ostringstream os;
        os << "packing: grain " << i << " at z = " << gz[i] << " m, r " << gr[i]
           << " m: it must lie between the side walls at z = +-" << 0.5 * depth
           << " m (overlapping them by at most 10% of its radius)";
        return os.str();
      }
    }
  } else {
    const double mean_area = kPi / 4 * p.d50 * p.d50 * (1.0 + 1.0 / 12.0);  // E[d^2] for d ~ U[.5,1.5] d50
    const double width = p.length - S.x_inner;
    const double gen_height = p.count * mean_area / (p.generation_area_fraction * width) + p.d50;
    GenerateParams gp;
    gp.count = p.count;
    gp.r_lo = 0.25 * p.d50;
    gp.r_hi = 0.75 * p.d50;
    gp.lo[0] = S.x_inner; gp.hi[0] = p.length;
    gp.lo[1] = S.y_inner; gp.hi[1] = S.y_inner + gen_height;
    gp.lo[2] = depth > 0 ? -0.5 * depth : -p.d50;
    gp.hi[2] = depth > 0 ? 0.5 * depth : p.d50;
    gp.planar = !(depth > 0);
    gp.seed = p.seed;
    Generated g = generate_grains(gp);
    if (!g.error.empty()) return g.error;
    gx = g.x; gy = g.y; gz = g.z; gr = g.r;
  }
  for (std::size_t i = 0; i < gr.size(); ++i) add_sphere(m, gr[i], depth > 0 ? 0 : kDofPlanar);

  double ymax = 0;
  for (std::size_t i = 0; i < gy.size(); ++i) ymax = std::max(ymax, gy[i] + gr[i]);
  const double umax = p.u_over_h_end * p.height;
  m.domain_lo[0] = -umax - 0.1 * p.length; m.domain_hi[0] = p.length + 0.05;
  m.domain_lo[1] = -0.05;                  m.domain_hi[1] = std::max(ymax, p.height) * 2 + 0.1;
  m.domain_lo[2] = -std::max(p.d50, depth); m.domain_hi[2] = std::max(p.d50, depth);

  // settling model: the same grains with settle friction and no contact moments
  Model settle = m;
  settle.numerics.damping = p.settle_damping;
  settle.numerics.contact_damping = 0;  // the standard settling: the push alone has a dashpot
  settle.material.friction_deg = p.settle_friction_deg;
  settle.numerics.rolling = m.numerics.rolling;  // same step variant: history layout identical
  settle.material.beta = 0;                      // ... but no rolling stiffness while settling
  std::string err = finalize_model(settle);
  if (!err.empty()) return err;
  err = finalize_model(m);
  if (!err.empty()) return err;
  S.settle = settle;
  S.push = m;

  State& s = S.state;
  init_state(m, s);
  std::size_t k = 0;
  for (; k < br.size(); ++k) { s.x[k] = bx[k]; s.y[k] = by[k]; s.z[k] = bz[k]; }
  for (std::size_t i = 0; i < gr.size(); ++i, ++k) {
    s.x[k] = gx[i]; s.y[k] = gy[i];
    if (depth > 0 && i < gz.size()) s.z[k] = gz[i];
  }
  for (std::size_t i = nboundary; i < m.size(); ++i) S.free_grains.push_back(static_cast<uint32_t>(i));
  return "";
}

BodyMeasure measure_body(const EarthPressureScene& sc, const Model& m, const State& s) {
  BodyMeasure b{};
  const double u = s.wall_dx[sc.wall];
  const double x0 = sc.x_inner + u, x1 = m.walls[sc.far].point[0];
  const double col = 2 * sc.d50;
  const int ncol = std::max(1, static_cast<int>((x1 - x0) / col));
  std::vector<double> top(ncol, 0.0);
  double vs = 0, as = 0;
  for (uint32_t i : sc.free_grains) {
    const double r = m.radius[i];
    int c = static_cast<int>((s.x[i] - x0) / col);
    if (c >= 0 && c < ncol) top[c] = std::max(top[c], s.y[i] + r);
    vs += 4.0 / 3.0 * kPi * r * r * r;
    as += kPi * r * r;
  }
  double sum = 0;
  int used = 0;
  for (double t : top) if (t > 0) { sum += t; ++used; }
  b.top = used ? sum / used : 0;
  b.area = (x1 - x0) * (b.top - sc.y_inner);
  b.e3d = vs > 0 ? (b.area * sc.layer_depth - vs) / vs : 0;
  b.e2d = as > 0 ? (b.area - as) / as : 0;
  return b;
}

}  // namespace dem
