// simulation.cc: the time step, specialised at compile time for the features a model uses.
#include "core/simulation.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <thread>
#include <type_traits>

#include <omp.h>

#include "core/contact_law.h"
#include "core/grain_stages.h"
#include "core/neighbor_list.h"
#include "core/pair_stages.h"
#include "core/step_views.h"

namespace dem {
namespace {

bool g_force_general = false;
bool g_scalar_loops = false;  // set_scalar_loops: the per-pair loops with branches, for tests

LawParams law_params(const Model& m) {
  LawParams p;
  p.E_c = m.material.E_c;
  p.nu_c = m.material.nu_c;
  p.tan_mu = m.tan_mu;
  p.beta = m.material.beta;
  p.eta = m.material.eta;
  p.rolling_min_radius = m.numerics.rolling_limit_radius == RollingLimitRadius::kMin;
  p.twisting = m.numerics.twisting;
  p.contact_damping = m.numerics.contact_damping;
  return p;
}

// the most threads a step uses (the job schema allows 256)
constexpr int kMaxThreads = 256;

// A barrier for the threads of a run of steps, used three times a step: each arriving thread
// counts itself in; the last one resets the count and opens the barrier by advancing the
// generation (release), which the others wait for (acquire), so what every thread wrote before
// it is visible to all after it (and the reset count to the next use). A thread reads the
// generation before it counts itself in: it cannot advance before this thread has arrived.
// The waiters spin, and then yield their core: after a long while when each thread has a core of
// its own, at once when there are more threads than cores (another job's threads, or the other
// thread of this step, may need it).
class SpinBarrier {
 public:
  // spin_limit: pauses before a waiter yields (set once: omp_get_num_procs() makes a system
  // call each time)
  explicit SpinBarrier(int spin_limit) : spin_limit_(spin_limit) {}
  // n: the number of threads that meet (omp_get_num_threads(), which may be fewer than asked)
  void wait(int n) {
    if (n <= 1) return;
    const int gen = gen_.load(std::memory_order_relaxed);
    if (count_.fetch_add(1, std::memory_order_acq_rel) + 1 == n) {
      count_.store(0, std::memory_order_relaxed);
      gen_.store(gen + 1, std::memory_order_release);
      return;
    }
    for (int spins = 0; gen_.load(std::memory_order_acquire) == gen;) {
      if (spins < spin_limit_) {
        ++spins;
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause();
#endif
      } else {
        std::this_thread::yield();
      }
    }
  }

  static constexpr int kSpins = 1 << 10;  // the spin limit when each thread has a core
  static constexpr int kSpinsShared = 64;  // when there are more threads than cores

 private:
  const int spin_limit_;
  std::atomic<int> count_{0};
  std::atomic<int> gen_{0};
};

// The layer's step runs its pairs and its integration as branch-free loops, vectorised, and the
// 3D step its pairs, where the build has 4-wide or wider vectors (AVX2, AVX-512: DEMD_NATIVE on
// such a machine). With 2-wide SSE2 (a portable x86-64 build) the layer's per-pair loop with
// branches is faster, since it skips the contact law of the pairs that are apart:
// bench/isa_compare.sh measures both builds (the layer's step; the 3D step was not measured in
// a portable build). set_scalar_loops forces the per-pair loops in any build.
#if defined(__AVX2__)
constexpr bool kVectorLoops = true;
#else
constexpr bool kVectorLoops = false;
#endif

// Stage 1 (serial, thread 0): the lists, the pair constants and the division for the coming
// step; returns the step's views of the arrays (the lists may have moved them).
template <class V>
StepViews prepare_step(const Model& m, State& s, const LawParams& lp, int T) {
  PairList& P = s.pairs;
  if (neighbor_lists_stale(m, s)) rebuild_neighbor_lists(m, s);
  // missing (a restored state), or made for another model (a state stepped by another model,
  // or a material changed after finalize_model)
  if (P.kn.size() != P.size() || P.kn_model != m.id || P.kn_E_c != m.material.E_c ||
      P.in_k.size() != P.size() || P.in_off.size() != m.size() + 1)
    fill_pair_constants(m, s);
  // a new division for a new list or thread count, and every kRebalanceSteps steps to follow
  // the threads' speeds (partition_pairs)
  constexpr int kRebalanceSteps = 200;
  if (P.part_threads != T || P.part_pair.empty() || P.part_pair.back() != P.size() ||
      P.part_grain.back() != m.size() || (T > 1 && P.part_age >= kRebalanceSteps) ||
      (V::kPlanar && P.ti_z.size() != P.size()))  // sized for another model
    partition_pairs(m, s, T);
  // the 3D pass of several ranges stores the torques of every pair (SpatialPassPair);
  // partition_pairs sizes them for the crossing pairs of the per-pair loop only
  if (!V::kPlanar && V::kVec && T > 1 && P.tj_y.size() != P.size())
    for (auto* v : {&P.ti_x, &P.ti_y, &P.ti_z, &P.tj_x, &P.tj_y, &P.tj_z}) v->resize(P.size(), 0.0);
  // the one-range 3D pass packs the grains' state and sums in the state's scratch
  if (!V::kPlanar && V::kVec && P.part_grain.size() == 2 &&
      s.pass_sums.size() != SpatialBlock::kSums * m.size()) {
    s.pass_state.resize(SpatialBlock::kState * m.size());
    s.pass_sums.resize(SpatialBlock::kSums * m.size());
  }
  ++P.part_age;
  return make_step_views(m, s, lp);
}

// Stages 2-4 of one step for thread tid of nth: stage 2a for the thread's ranges (the crossing
// pairs, or with the vectorised loops its share of all pairs, PairList::part_pass), the barrier,
// then for each of its ranges stage 2b (each grain's sums of its pairs, in pair order) and
// stages 3-4 (wall contacts, motion). No thread reads or writes another's grains after the
// barrier. The thread's busy time (the wait excluded) goes into the next division. The 3D
// vectorised step of one range (one thread) has no stage 2a: its pass adds each block's forces
// and torques to the grains as it goes (spatial_pairs).
template <class V>
void thread_step(const StepViews& v, PairList& P, SpinBarrier& barrier, int tid, int nth,
                 StepSums& sums) {
  const int S = v.ranges;
  const double t_start = S > 1 ? omp_get_wtime() : 0.0;
  const bool pass_first = V::kVec && (V::kPlanar || S > 1);
  for (int t = tid; t < S; t += nth) {
    if constexpr (V::kVec) {
      if (pass_first) pair_pass<V>(v, v.p.part_pass[t], v.p.part_pass[t + 1], sums);
    } else {
      crossing_pairs<V>(v, t, sums);
    }
  }
  const double t_wait = S > 1 ? omp_get_wtime() : 0.0;
  barrier.wait(nth);
  const double t_resume = S > 1 ? omp_get_wtime() : 0.0;
  for (int t = tid; t < S; t += nth) {
    if constexpr (V::kVec) {
      if (pass_first) gather_pair_sums<V>(v, t);
      else if constexpr (!V::kPlanar) spatial_pairs<V>(v, sums);
    } else {
      pair_loop<V>(v, t, sums);
    }
    walls_and_motion<V>(v, v.p.part_grain[t], v.p.part_grain[t + 1], sums);
  }
  // the vectorised pass has its own division and its own times
  if (S > 1 && tid < static_cast<int>(P.part_busy.size())) {
    if (V::kVec) {
      P.part_busy_pass[tid] += t_wait - t_start;
      P.part_busy[tid] += omp_get_wtime() - t_resume;
    } else {
      P.part_busy[tid] += (t_wait - t_start) + (omp_get_wtime() - t_resume);
    }
  }
}

// Stage 5 (serial, thread 0): the walls' resultants (in a fixed order) and motion, and the
// step's sums over the threads (a max and an integer sum: the same for any order).
void finish_step(const Model& m, State& s, double dt, const StepSums& all) {
  const WallPairList& WP = s.wall_pairs;
  const std::size_t nw = m.walls.size();
  for (std::size_t w = 0; w < nw; ++w) s.wall_fx[w] = s.wall_fy[w] = s.wall_fz[w] = 0;
  // the contacts' forces, in order; a run of contacts on the same wall (neighbouring grains
  // along a wall: the grains are numbered by cell) is summed in registers, and so are the
  // attached grains' forces below (the scene's rows are runs): the same additions in the same
  // order as one at a time into the wall's sums in memory, which waited on each store
  const uint32_t* cw = WP.w.data();
  const std::size_t nc = WP.size();
  for (std::size_t k = 0; k < nc;) {
    const uint32_t w = cw[k];
    double fx = s.wall_fx[w], fy = s.wall_fy[w], fz = s.wall_fz[w];
    for (; k < nc && cw[k] == w; ++k) {
      fx -= WP.f_x[k]; fy -= WP.f_y[k]; fz -= WP.f_z[k];
    }
    s.wall_fx[w] = fx; s.wall_fy[w] = fy; s.wall_fz[w] = fz;
  }
  const uint32_t* att = m.attached_grains.data();
  const std::size_t na = m.attached_grains.size();
  for (std::size_t q = 0; q < na;) {
    const int w = m.attached_wall[att[q]];
    double fx = s.wall_fx[w], fy = s.wall_fy[w], fz = s.wall_fz[w];
    for (; q < na && m.attached_wall[att[q]] == w; ++q) {
      const uint32_t i = att[q];
      fx += s.fx[i]; fy += s.fy[i]; fz += s.fz[i];
    }
    s.wall_fx[w] = fx; s.wall_fy[w] = fy; s.wall_fz[w] = fz;
  }
  for (std::size_t w = 0; w < nw; ++w) {
    s.wall_dx[w] += dt * s.wall_vx[w];
    s.wall_dy[w] += dt * s.wall_vy[w];
    s.wall_dz[w] += dt * s.wall_vz[w];
  }
  s.max_disp2 = std::max(s.max_disp2, all.disp2);
  s.max_overlap_ratio = all.overlap;
  s.contacts = all.contacts;
  s.time += dt;
  ++s.step;
}

// n steps for any number of threads T, with before_step (if any) called before each. A step is
// stage 1 (prepare_step), stages 2-4 (thread_step) and stage 5 (finish_step). One thread runs
// them without an OpenMP region. T threads form one team for the n steps: at each step thread 0
// alone calls before_step and does the serial stages 1 and 5 while the others wait, and the
// threads meet three times a step at a spinning barrier (before the step, inside it, after it).
// A region per step cost its fork and join, 2.6-2.7 us on this machine against 0.03-0.05 us for
// a barrier (dem_bench_thread_cost sync), about a tenth of the seed scene's step on two threads.
//
// The grains are divided into T contiguous ranges, each with the pairs whose i it holds
// (PairList::part_*, made by partition_pairs), and thread t takes range t at every step, so its
// grains stay in its core's cache (ranges handed out dynamically ran slower on two threads than
// one thread alone here: the data moved between the cores). A pair whose j lies in another range
// (a crossing pair: a few per cent, along the ranges' borders) is computed first and stored;
// after the barrier each thread adds, for each of its grains, the stored crossing contributions
// and then those of its own pairs, straight into the grain's accumulators, and integrates its
// grains. A grain's contributions are added in increasing pair index for any division (the
// crossing pairs into a grain have smaller indices than its own), so the result is bitwise the
// same for any thread count; one thread does exactly the same with no crossing pairs.
template <class V>
void steps_impl(const Model& m, State& s, int64_t n, const StepHook* before_step) {
  const int T = std::min(std::max(1, m.numerics.threads), kMaxThreads);
  const LawParams lp = law_params(m);
  // a spinning barrier: the OpenMP one makes a futex system call at every use
  SpinBarrier barrier(T > 1 && T > omp_get_num_procs() ? SpinBarrier::kSpinsShared
                                                       : SpinBarrier::kSpins);
  if (T == 1) {
    for (int64_t q = 0; q < n; ++q) {
      if (before_step) (*before_step)(s);
      const StepViews v = prepare_step<V>(m, s, lp, 1);
      StepSums sums;
      thread_step<V>(v, s.pairs, barrier, 0, 1, sums);
      finish_step(m, s, v.prm.dt, sums);
    }
    return;
  }
  struct alignas(64) PaddedSums : StepSums {};  // a cache line each
  PaddedSums sums[kMaxThreads];
  StepViews views;
  // an exception of thread 0's serial part (a list that cannot grow) ends the run of steps for
  // every thread, and is thrown again after the region (none may leave it)
  std::exception_ptr error;
  bool stop = false;
#pragma omp parallel num_threads(T)
  {
    // tid and nth from the region (a caller's enclosing region has its own thread numbers)
    const int tid = omp_get_thread_num(), nth = omp_get_num_threads();
    for (int64_t q = 0; q < n; ++q) {
      if (tid == 0) {
        try {
          if (before_step) (*before_step)(s);
          views = prepare_step<V>(m, s, lp, T);
        } catch (...) {
          error = std::current_exception();
          stop = true;
        }
      }
      barrier.wait(nth);
      if (stop) break;
      sums[tid] = PaddedSums{};
      thread_step<V>(views, s.pairs, barrier, tid, nth, sums[tid]);
      barrier.wait(nth);
      if (tid == 0) {
        StepSums all;
        for (int t = 0; t < nth; ++t) {
          all.overlap = std::max(all.overlap, sums[t].overlap);
          all.disp2 = std::max(all.disp2, sums[t].disp2);
          all.contacts += sums[t].contacts;
        }
        finish_step(m, s, views.prm.dt, all);
      }
    }
  }
  if (error) std::rethrow_exception(error);
}

using StepFn = void (*)(const Model&, State&, int64_t, const StepHook*);

// The step of a variant, with the vectorised passes or the per-pair loops.
template <bool P, bool R, bool D, RollingLaw L>
StepFn variant_step(bool vec) {
  return vec ? &steps_impl<StepVariant<P, R, D, true, L>> : &steps_impl<StepVariant<P, R, D, false, L>>;
}

// With rolling resistance, the moment law's form is part of the variant (a template parameter,
// no branch per contact); its name is added to the variant's (the default's adds none).
template <bool P, bool D>
StepFn rolling_step(bool vec, RollingLaw law, const char** suffix) {
  switch (law) {
    case RollingLaw::kElastic: *suffix = "+elastic_moment"; return variant_step<P, true, D, RollingLaw::kElastic>(vec);
    case RollingLaw::kTotal: *suffix = "+total_moment"; return variant_step<P, true, D, RollingLaw::kTotal>(vec);
    case RollingLaw::kIncremental: break;
  }
  *suffix = "";
  return variant_step<P, true, D, RollingLaw::kIncremental>(vec);
}

// The step for the model's features; *name its variant, *vector_loops whether it runs the
// vectorised passes.
StepFn select(const Model& m, const char** name, bool* vector_loops = nullptr) {
  const bool planar = m.planar && !g_force_general;
  const bool rolling = m.numerics.rolling;
  const bool damping = m.numerics.damping > 0;
  const bool vec = kVectorLoops && !g_scalar_loops;
  const RollingLaw law = m.numerics.rolling_law;
  if (vector_loops) *vector_loops = vec;
  static thread_local std::string named;  // the name with the moment law's form
  const char* suffix = "";
#define DEM_SEL(P, R, D, NAME)                                                   \
  if (planar == P && rolling == R && damping == D) {                             \
    StepFn f;                                                                    \
    if constexpr (R) f = rolling_step<P, D>(vec, law, &suffix);                  \
    else f = variant_step<P, R, D, RollingLaw::kIncremental>(vec);               \
    if (name) {                                                                  \
      named = std::string(NAME) + suffix;                                        \
      *name = named.c_str();                                                     \
    }                                                                            \
    return f;                                                                    \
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
    // in index order (no vector reduction): the same sum on every build, so a run resumed on a
    // machine with another vector width takes the same decisions
    for (std::size_t i = c; i < e; ++i) part += f(i);
    total += part;
  }
  return total;
}

}  // namespace

void step(const Model& m, State& s) { select(m, nullptr)(m, s, 1, nullptr); }

void steps(const Model& m, State& s, int64_t n, const StepHook& before_step) {
  if (n <= 0) return;
  select(m, nullptr)(m, s, n, before_step ? &before_step : nullptr);
}

std::string step_variant(const Model& m) {
  const char* name = "";
  select(m, &name);
  return name;
}

void set_force_general_kernel(bool on) { g_force_general = on; }

void set_scalar_loops(bool on) { g_scalar_loops = on; }

bool step_vector_loops(const Model& m) {
  bool vec = false;
  select(m, nullptr, &vec);
  return vec;
}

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

// A damped oscillator whose damping force uses the velocity of half a step before (as the
// leapfrog's does) is stable for omega dt < 2 (sqrt(1 + z^2) - z), z its damping ratio
// (Belytschko, Liu & Moran 2000, "Nonlinear Finite Elements for Continua and Structures",
// sec. 6.2). The stiffness estimate sqrt(m / sum K_n) gives a lone pair omega dt = sqrt(2)
// dt_safety, and a chain's fastest mode the damping ratio sqrt(2) zeta: the safety factor is held
// at 0.9 of sqrt(2) (sqrt(1 + 2 zeta^2) - sqrt(2) zeta) (0.84 at zeta = 0.3, so the accurate
// preset's 0.8 stands; 1 without a dashpot, 1.27, is never reached).
double dashpot_safety_cap(double zeta) {
  const double r2 = std::sqrt(2.0);
  return 0.9 * r2 * (std::sqrt(1 + 2 * zeta * zeta) - r2 * zeta);
}

void choose_time_step(const Model& m, State& s) {
  double safety = m.numerics.dt_safety;
  if (m.numerics.contact_damping > 0) safety = std::min(safety, dashpot_safety_cap(m.numerics.contact_damping));
  s.dt = m.numerics.dt > 0 ? m.numerics.dt : safety * stable_dt(m, s);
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
  // branch-free terms (selects), so that the sums vectorise: this runs at every series sample
  const double* fx = s.fx.data(); const double* fy = s.fy.data(); const double* fz = s.fz.data();
  const double* im = m.inv_mass.data();
  const double fsum = chunked_sum(m.size(), [&](std::size_t i) {
    const double f = std::sqrt(fx[i] * fx[i] + fy[i] * fy[i] + fz[i] * fz[i]);
    return im[i] == 0 ? 0.0 : f;
  });
  std::size_t nfree = 0;
  for (double v : m.inv_mass) nfree += v != 0;
  const PairList& P = s.pairs;
  const double* pfn = P.fn.data(); const double* px = P.f_x.data(); const double* py = P.f_y.data();
  const double* pz = P.f_z.data();
  double csum = chunked_sum(P.size(), [&](std::size_t k) {
    const double f = std::sqrt(px[k] * px[k] + py[k] * py[k] + pz[k] * pz[k]);
    return pfn[k] > 0 ? f : 0.0;
  });
  const WallPairList& W = s.wall_pairs;
  csum += chunked_sum(W.size(), [&](std::size_t k) {
    const double f = std::sqrt(W.f_x[k] * W.f_x[k] + W.f_y[k] * W.f_y[k] + W.f_z[k] * W.f_z[k]);
    return W.fn[k] > 0 ? f : 0.0;
  });
  std::size_t nc = 0;
  for (double v : P.fn) nc += v > 0;
  for (double v : W.fn) nc += v > 0;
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
