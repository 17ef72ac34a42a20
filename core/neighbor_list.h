// neighbor_list.h: Verlet lists with a skin, built from a uniform cell grid in O(N).
//
// Why this design: a grain-grain pair enters the list when its gap is below the skin, and the list
// is rebuilt only when some grain has moved more than half the skin since the last build (or a
// wall has moved, together with a grain, more than the skin), so the expensive search runs every
// few tens of steps. The grid spans the model's domain; in a one-grain layer it has a single cell
// layer in z, so a planar scene pays for 9 neighbour cells, not 27. The pair list is sorted by
// (i, j) so that history can be carried over by a merge, and so that each grain adds its
// contributions in pair order whatever the number of threads (bitwise the same results).
#pragma once
#include "core/model.h"
#include "core/state.h"

namespace dem {

// Rebuilds the grain-grain and grain-wall candidate lists, carries contact history over and
// refreshes the reference positions. Allocates only when the lists outgrow their capacity.
void rebuild_neighbor_lists(const Model& m, State& s);

// Sets the skin [m] (> 0) and rebuilds the lists. The history is carried over and every pair in
// contact is listed at any skin, so forces and results are unchanged; only the pairs that are
// apart and the rebuild interval change.
void set_skin(const Model& m, State& s, double skin);

// The skin of a quasi-static phase [m] (earth_pressure's push, the element tests' compaction and
// shear): Numerics::skin when given, else 0.1 x the mean radius (settling keeps the default
// 0.3 x, rebuild_neighbor_lists). The grains creep there, so a thin skin still rebuilds the lists
// rarely, and it lists fewer pairs that are apart, which the vectorised passes compute like the
// others (5-10% of the push's time at d50 = 5 mm: dem_bench_throughput scene --skin S; about
// 1.13 times on the triaxial job: docs/performance.md, "The triaxial job").
double quasi_static_skin(const Model& m);

// Fills the pair constants (PairList::kn, inv_rmin, ra, rb) from the radii; rebuild_neighbor_lists calls
// it, and the step calls it when they are missing (e.g. after a state was restored).
void fill_pair_constants(const Model& m, State& s);

// Divides the step among `threads` threads (PairList::part_*): grains in contiguous index ranges
// holding about equal numbers of pairs, the crossing pairs listed per thread and per grain. The
// step calls it when the list or the thread count changed.
void partition_pairs(const Model& m, State& s, int threads);

// True when the lists must be rebuilt before computing forces at the current positions.
bool neighbor_lists_stale(const Model& m, const State& s);

}  // namespace dem
