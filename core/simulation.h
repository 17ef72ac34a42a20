// simulation.h: one time step of the DEM, `step(const Model&, State&)`, and the quantities that
// observers read between steps (energies, unbalanced force, a state hash, the stable time step).
//
// A step reads as a list of stages (simulation.cc: prepare_step, thread_step, finish_step):
//   1. neighbour lists: rebuilt only when stale (neighbor_list.h);
//   2. grain-grain contact law, eqs. 1-6 of the paper (contact_law.h), one pass over the pairs,
//      and each grain's sums of its pairs in a fixed order (pair_stages.h);
//   3. grain-wall contact law, the wall acting as a grain of the same radius (grain_stages.h);
//   4. per grain: gravity, Cundall local damping (eq. 7), leapfrog update of velocity, position
//      and rotation, with blocked DOFs held (grain_stages.h);
//   5. walls and attached grains move with their prescribed velocity; wall resultants summed.
// The stages read and write the state through views of its arrays (step_views.h).
// The step is specialised at compile time for planar (one-grain layer) vs 3D motion, with or
// without rolling resistance and damping, so an unused feature costs nothing.
#pragma once
#include <cstdint>
#include <functional>
#include <string>

#include "core/model.h"
#include "core/state.h"

namespace dem {

// Advances the state by one time step s.dt. Never allocates except when a neighbour list
// outgrows its capacity. Thread count from m.numerics.threads; the result is bitwise the same
// for any thread count.
void step(const Model& m, State& s);

// Called before each step of steps(), on one thread with no step work running (e.g. to set a
// wall's velocity from the state).
using StepHook = std::function<void(State&)>;

// Advances n steps, bitwise as n calls of step() after each calling before_step (if given)
// would. With several threads, one team of threads does all n steps (cheaper than a team per
// step: simulation.cc). An exception of before_step or of the serial stages (a list that cannot
// grow) ends the run of steps and is thrown on.
void steps(const Model& m, State& s, int64_t n, const StepHook& before_step = nullptr);

// Which compiled variant step() uses for this model (for benchmarks and tests).
std::string step_variant(const Model& m);

// Forces the general 3D kernel even for a planar model (tests compare the two).
void set_force_general_kernel(bool on);

// Forces the per-pair loops with branches where the build would run the vectorised, branch-free
// pass (AVX2 or wider); tests and benchmarks compare the two, which must agree to the bit.
void set_scalar_loops(bool on);
// Whether step() runs the vectorised passes for this model (false with set_scalar_loops, or in a
// build without AVX2).
bool step_vector_loops(const Model& m);

// Stable time-step estimates [s].
double pwave_dt(const Model& m);                 // min R / sqrt(E_c / rho)
double stiffness_dt(const Model& m, const State& s);  // min sqrt(m/K), sqrt(I/K_rot) over grains
double stable_dt(const Model& m, const State& s);     // min of the two

// Sets s.dt from the model: numerics.dt if given, else dt_safety * stable_dt.
void choose_time_step(const Model& m, State& s);
// The largest dt_safety a normal dashpot of damping ratio zeta keeps stable, with a margin
// (numerics.contact_damping; see choose_time_step): 0.9 sqrt(2) (sqrt(1 + 2 zeta^2) - sqrt(2) zeta).
double dashpot_safety_cap(double zeta);

// Observers (deterministic: chunked sums in a fixed order). Energies in J, forces in N.
double kinetic_energy(const Model& m, const State& s);  // translational + rotational, free grains,
                                                        // of the inertial (scaled) masses
double elastic_energy(const Model& m, const State& s);  // springs of all touching contacts
double gravity_energy(const Model& m, const State& s);  // -sum m g.x over free grains
// Unbalanced force ratio: mean |resultant force| over free grains / mean |contact normal force|.
double unbalanced_force(const Model& m, const State& s);

// FNV-1a hash of positions, velocities, angular velocities, rotations and contact history.
uint64_t state_hash(const State& s);

}  // namespace dem
