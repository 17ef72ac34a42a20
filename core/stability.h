// stability.h: the low-cost stability guard run every numerics.guard_interval steps.
//
// It catches the ways an explicit DEM run goes wrong: non-finite values, an overlap beyond a
// fraction of the radius (time step too large or stiffness too low for the load), kinetic energy
// growing without a source, grains leaving the domain. The message says what happened, when,
// and what to change.
#pragma once
#include <string>

#include "core/model.h"
#include "core/state.h"

namespace dem {

struct GuardState {
  double ke_prev = -1;      // kinetic energy at the previous check [J]
  double work_budget = 0;   // energy the sources (gravity, walls) may have put in since the
                            // first check, summed over checks (an upper bound) [J]
  double e_ref = -1;        // kinetic + elastic energy at the first check [J]
  int growth_checks = 0;    // consecutive checks with unexplained growth
  // work of sources the check cannot see from the state at its own step, summed by the scene
  // since the last check (e.g. a servo-driven wall's sum of |F.v| dt over each step: its power
  // at the check alone misses the impacts between checks); added to the sources, then zeroed [J]
  double external_work = 0;
};

// Returns "" when healthy, else the error text.
std::string check_stability(const Model& m, const State& s, GuardState& g);

}  // namespace dem
