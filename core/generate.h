// generate.h: random non-overlapping grain positions in a box (random sequential addition).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace dem {

struct GenerateParams {
  std::size_t count = 0;           // grains to place
  double r_lo = 0, r_hi = 0;       // radii uniform in [r_lo, r_hi] [m] (diameters uniform, as the paper)
  double lo[3] = {0, 0, 0};        // box the grain surfaces must stay inside [m]
  double hi[3] = {0, 0, 0};
  bool planar = false;             // centres at z = (lo+hi)/2
  uint64_t seed = 1;
  double gap = 0;                  // minimum surface gap between grains [m]
  int max_attempts_per_grain = 2000;
};

struct Generated {
  std::vector<double> x, y, z, r;  // [m]
  std::string error;               // non-empty when the box could not take them all
};

// Places grains largest first (better filling), sorted afterwards by cell for memory locality.
Generated generate_grains(const GenerateParams& p);

}  // namespace dem
