// generate.cc: random sequential addition with a cell grid for the overlap checks.
#include "core/generate.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

namespace dem {

Generated generate_grains(const GenerateParams& p) {
  Generated g;
  if (p.count == 0) return g;
  if (!(p.r_lo > 0) || !(p.r_hi >= p.r_lo)) {
    g.error = "generate: radii must satisfy 0 < r_lo <= r_hi";
    return g;
  }
  std::mt19937_64 rng(p.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> radii(p.count);
  for (double& r : radii) r = p.r_lo + (p.r_hi - p.r_lo) * u01(rng);
  std::sort(radii.begin(), radii.end(), std::greater<double>());

  const double cell = 2 * p.r_hi + p.gap;
  int n[3];
  for (int k = 0; k < 3; ++k) n[k] = std::max(1, static_cast<int>((p.hi[k] - p.lo[k]) / cell));
  if (p.planar) n[2] = 1;
  std::vector<std::vector<uint32_t>> cells(static_cast<std::size_t>(n[0]) * n[1] * n[2]);
  auto cell_of = [&](double c, int k) {
    int v = static_cast<int>((c - p.lo[k]) / (p.hi[k] - p.lo[k]) * n[k]);
    return std::min(n[k] - 1, std::max(0, v));
  };
  const double zmid = 0.5 * (p.lo[2] + p.hi[2]);
  for (std::size_t a = 0; a < p.count; ++a) {
    const double r = radii[a];
    bool placed = false;
    for (int t = 0; t < p.max_attempts_per_grain && !placed; ++t) {
      double c[3];
      for (int k = 0; k < 3; ++k) c[k] = p.lo[k] + r + (p.hi[k] - p.lo[k] - 2 * r) * u01(rng);
      if (p.planar) c[2] = zmid;
      if (c[0] < p.lo[0] + r || c[0] > p.hi[0] - r || c[1] < p.lo[1] + r || c[1] > p.hi[1] - r) continue;
      int ci[3] = {cell_of(c[0], 0), cell_of(c[1], 1), p.planar ? 0 : cell_of(c[2], 2)};
      bool ok = true;
      for (int dz = -1; dz <= 1 && ok; ++dz)
        for (int dy = -1; dy <= 1 && ok; ++dy)
          for (int dx = -1; dx <= 1 && ok; ++dx) {
            const int x = ci[0] + dx, y = ci[1] + dy, z = ci[2] + dz;
            if (x < 0 || y < 0 || z < 0 || x >= n[0] || y >= n[1] || z >= n[2]) continue;
            for (uint32_t o : cells[(static_cast<std::size_t>(z) * n[1] + y) * n[0] + x]) {
              const double ddx = g.x[o] - c[0], ddy = g.y[o] - c[1], ddz = g.z[o] - c[2];
              const double md = g.r[o] + r + p.gap;
              if (ddx * ddx + ddy * ddy + ddz * ddz < md * md) { ok = false; break; }
            }
          }
      if (!ok) continue;
      cells[(static_cast<std::size_t>(ci[2]) * n[1] + ci[1]) * n[0] + ci[0]].push_back(
          static_cast<uint32_t>(g.x.size()));
      g.x.push_back(c[0]); g.y.push_back(c[1]); g.z.push_back(c[2]); g.r.push_back(r);
      placed = true;
    }
    if (!placed) {
      std::ostringstream os;
      os << "generate: could place only " << a << " of " << p.count
         << " grains in the box; enlarge the generation volume or reduce the count";
      g.error = os.str();
      return g;
    }
  }
  // sort by cell (row-major in y then x) for memory locality of neighbour access
  std::vector<std::size_t> idx(g.x.size());
  std::iota(idx.begin(), idx.end(), 0);
  auto key = [&](std::size_t i) {
    return (static_cast<int64_t>(cell_of(g.z[i], 2)) * n[1] + cell_of(g.y[i], 1)) * n[0] + cell_of(g.x[i], 0);
  };
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return key(a) < key(b); });
  Generated s;
  for (std::size_t i : idx) {
    s.x.push_back(g.x[i]); s.y.push_back(g.y[i]); s.z.push_back(g.z[i]); s.r.push_back(g.r[i]);
  }
  return s;
}

}  // namespace dem
