// test_scenes.h: tiny inline scenes shared by the core tests.
#pragma once
#include <gtest/gtest.h>

#include <cmath>

#include "core/generate.h"
#include "core/model.h"
#include "core/simulation.h"
#include "core/state.h"

namespace dem::testing {

constexpr double kPi = 3.14159265358979323846;

// A model with no walls and a big domain; material from arguments, no gravity, no damping.
inline Model empty_model(double E = 1e7, double friction_deg = 30, bool rolling = false) {
  Model m;
  m.material.E_c = E;
  m.material.friction_deg = friction_deg;
  m.gravity[0] = m.gravity[1] = m.gravity[2] = 0;
  m.numerics.damping = 0;
  m.numerics.rolling = rolling;
  for (int k = 0; k < 3; ++k) { m.domain_lo[k] = -1; m.domain_hi[k] = 1; }
  return m;
}

inline Wall plane(double px, double py, double pz, double nx, double ny, double nz,
                  double friction_deg = 30) {
  Wall w;
  w.point[0] = px; w.point[1] = py; w.point[2] = pz;
  w.normal[0] = nx; w.normal[1] = ny; w.normal[2] = nz;
  w.friction_deg = friction_deg;
  return w;
}

// A dense random packing of n grains settled for a while in a planar (or 3D) box. It asserts:
// call it as ASSERT_NO_FATAL_FAILURE(dense_box(...)) so that a failure stops the test.
inline void dense_box(Model& m, State& s, std::size_t n, bool planar, uint64_t seed = 7) {
  const double r = 0.001;
  m = Model{};
  m.material.E_c = 1e6;   // soft grains: a larger stable time step, quick settling
  m.gravity[1] = -100;    // strong gravity compacts the box in a few thousand steps
  m.numerics.damping = 0.2;
  const double w = planar ? std::sqrt(n * 1.0) * 2.6 * r : std::cbrt(n * 1.0) * 2.6 * r;
  GenerateParams gp;
  gp.count = n; gp.r_lo = 0.5 * r; gp.r_hi = 1.5 * r; gp.seed = seed; gp.planar = planar;
  gp.lo[0] = 0; gp.hi[0] = w; gp.lo[1] = 0; gp.hi[1] = 1.4 * w;
  gp.lo[2] = planar ? -1.5 * r : 0; gp.hi[2] = planar ? 1.5 * r : w;
  Generated g = generate_grains(gp);
  ASSERT_EQ(g.error, "");
  for (std::size_t i = 0; i < g.r.size(); ++i) add_sphere(m, g.r[i], planar ? kDofPlanar : 0);
  m.walls.push_back(plane(0, 0, 0, 0, 1, 0));
  m.walls.push_back(plane(0, 0, 0, 1, 0, 0));
  m.walls.push_back(plane(w, 0, 0, -1, 0, 0));
  if (!planar) {
    m.walls.push_back(plane(0, 0, 0, 0, 0, 1));
    m.walls.push_back(plane(0, 0, w, 0, 0, -1));
  }
  m.domain_lo[0] = -0.01; m.domain_hi[0] = w + 0.01;
  m.domain_lo[1] = -0.01; m.domain_hi[1] = 3 * w + 0.01;
  m.domain_lo[2] = planar ? -0.002 : -0.01; m.domain_hi[2] = planar ? 0.002 : w + 0.01;
  ASSERT_EQ(finalize_model(m), "");
  init_state(m, s);
  s.x = g.x; s.y = g.y; s.z = g.z;
  s.dt = 0.3 * pwave_dt(m);
  for (int k = 0; k < 6000; ++k) step(m, s);  // settle into a dense packing
  choose_time_step(m, s);
}

}  // namespace dem::testing
