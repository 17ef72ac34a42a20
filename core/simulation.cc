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
#include "core/neighbor_list.h"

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
  return p;
}

// A pair whose squared centre distance is at least (Ra + Rb)^2 times this is apart for sure (its
// rounded distance cannot be below Ra + Rb): the per-pair loop skips the square root of such pairs
constexpr double kApartSquares = 1.000000000000001;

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

// Cundall local non-viscous damping (eq. 7) applied to one acceleration component a, with the
// velocity at the current time estimated as v(t) = v(t - dt/2) + a dt/2 (YADE NewtonIntegrator).
// F_damped = F - alpha sgn(v) |F| = F (1 - alpha sgn(F v)).
inline double damp(double a, double v_half, double dt, double alpha) {
  const double v = v_half + 0.5 * dt * a;
  const double fv = a * v;
  const double sgn = static_cast<double>((fv > 0) - (fv < 0));
  return a * (1.0 - alpha * sgn);
}

// The same written with selects, which the vectoriser accepts (the integer form above is the
// faster one in scalar code); the result is the same to the bit.
inline double damp_select(double a, double v_half, double dt, double alpha) {
  const double v = v_half + 0.5 * dt * a;
  const double fv = a * v;
  const double sgn = (fv > 0 ? 1.0 : 0.0) - (fv < 0 ? 1.0 : 0.0);
  return a * (1.0 - alpha * sgn);
}

// Leapfrog update of one translational or rotational component (blocked components keep their
// prescribed velocity).
template <bool kDamping>
inline void advance(double& v, double a, double dt, double alpha, bool blocked) {
  if (blocked) return;
  if (kDamping) a = damp(a, v, dt, alpha);
  v += dt * a;
}

// The grains' data of a block of consecutive pairs, copied into contiguous arrays by scalar loads
// and stores for the vectorised pass to read in order. The vector gathers that the pass did
// instead (ten per pair) took longer: the block is 1.06 times faster on one thread
// (docs/performance.md). A copy through AVX-512 permutations of windows of 16 grains, made
// for the runs of nearby indices in consecutive pairs, was slower still: the j of eight
// consecutive pairs lie in three or more such runs.
#if defined(__clang__)
#define DEMD_NO_VECTORIZE_FN __attribute__((noinline))
#define DEMD_NO_VECTORIZE_LOOP _Pragma("clang loop vectorize(disable)")
#elif defined(__GNUC__)
#define DEMD_NO_VECTORIZE_FN __attribute__((noinline, optimize("no-tree-vectorize")))
#define DEMD_NO_VECTORIZE_LOOP
#else
#define DEMD_NO_VECTORIZE_FN
#define DEMD_NO_VECTORIZE_LOOP
#endif
struct PairBlock {
  static constexpr std::size_t kSize = 128;  // pairs; the block's 6 arrays, 6 KiB, stay in L1
  // j's position and velocity relative to i's [m, m/s] (the differences the pass takes, computed
  // here: fewer stores), and the two spins [1/s]
  double dx[kSize], dy[kSize], dvx[kSize], dvy[kSize], wa[kSize], wb[kSize];
  // pairs [0, n) of the block, with indices pi, pj; not vectorised (that would gather again):
  // GCC's optimize attribute (the compiler of this project's Debian toolchain), Clang's loop
  // pragma
  DEMD_NO_VECTORIZE_FN void fill(
      std::size_t n, const uint32_t* __restrict pi, const uint32_t* __restrict pj,
      const double* __restrict x, const double* __restrict y, const double* __restrict vx,
      const double* __restrict vy, const double* __restrict wz) {
    DEMD_NO_VECTORIZE_LOOP
    for (std::size_t q = 0; q < n; ++q) {
      const uint32_t a = pi[q], b = pj[q];
      dx[q] = x[b] - x[a]; dy[q] = y[b] - y[a];
      dvx[q] = vx[b] - vx[a]; dvy[q] = vy[b] - vy[a];
      wa[q] = wz[a]; wb[q] = wz[b];
    }
  }
};

// Stage 2 of the layer's step for the pairs [k0, k1): the planar contact law (eqs. 1-6) of every
// pair, written without branches so that the compiler can vectorise the loop (the grains' data
// copied per block of pairs, PairBlock, the pair's data contiguous). A pair that is apart gets U = 0 and zero
// history, hence zero force and torques: eq. 1's "no tension" and the loss of its history.
// Outputs per pair: fn, the force on j (fx, fy) and the torques about z on i (ti) and j (tj);
// they are added to the grains afterwards, in pair order, by the caller. For a pair in contact
// the arithmetic is that of planar_contact_kn, operation for operation.
template <bool kRolling, bool kMinRadius>
void planar_pair_pass(const LawParams& lp_in, double dt, std::size_t k0, std::size_t k1,
                      const uint32_t* __restrict pi, const uint32_t* __restrict pj,
                      const double* __restrict x, const double* __restrict y,
                      const double* __restrict vx, const double* __restrict vy,
                      const double* __restrict wz, const double* __restrict pra,
                      const double* __restrict prb, const double* __restrict kn,
                      const double* __restrict inv_rmin,
                      double* __restrict ft, double* __restrict mz, double* __restrict fn,
                      double* __restrict fx, double* __restrict fy, double* __restrict ti,
                      double* __restrict tj, double& maxov, int64_t& ncont) {
  // the choice of eq. 6's radius as a constant, so that no flag is read inside the loop (a flag
  // there keeps the compiler from vectorising it)
  LawParams lp = lp_in;
  lp.rolling_min_radius = kMinRadius;
  double mo = maxov;
  int64_t nc = 0;
  alignas(64) PairBlock blk;
  for (std::size_t kb = k0; kb < k1; kb += PairBlock::kSize) {
    const std::size_t nb = std::min(PairBlock::kSize, k1 - kb);
    blk.fill(nb, pi + kb, pj + kb, x, y, vx, vy, wz);
    // no pair writes what another reads; the max and the count are the only reductions
#pragma omp simd reduction(max : mo) reduction(+ : nc)
    for (std::size_t q = 0; q < nb; ++q) {
      const std::size_t k = kb + q;
      const double ra = pra[k], rb = prb[k];
      const double dx = blk.dx[q], dy = blk.dy[q];
      const double d2 = dx * dx + dy * dy;
      const double rs = ra + rb;
      const double d = std::sqrt(d2);
      const bool c = d < rs;  // touching as in the per-pair loop (a NaN distance is apart)
      const double inv = 1.0 / d;
      const double U = c ? rs - d : 0.0;
      const double ft0 = ft[k], mz0 = mz[k];
      double t = c ? ft0 : 0.0, mm = c ? mz0 : 0.0;
      double fxk, fyk, ta, tb;
      fn[k] = planar_contact_kn<kRolling>(lp, lp.tan_mu, kn[k], dx * inv, dy * inv, U, ra, rb,
                                          blk.dvx[q], blk.dvy[q], blk.wa[q], blk.wb[q], dt, t,
                                          mm, fxk, fyk, ta, tb);
      // a pair apart stores exact zeros (the clamp to [-0, 0] may leave -0.0), so that its history
      // is byte for byte that of the scalar path
      ft[k] = c ? t : 0.0;
      mz[k] = c ? mm : 0.0;
      fx[k] = c ? fxk : 0.0;
      fy[k] = c ? fyk : 0.0;
      ti[k] = c ? ta : 0.0;
      tj[k] = c ? tb : 0.0;
      mo = std::max(mo, U * inv_rmin[k]);
      nc += c;
    }
  }
  maxov = mo;
  ncont += nc;
}

// The grains' data of a block of consecutive pairs for the 3D pass, as PairBlock: j's position
// and velocity relative to i's [m, m/s] and both spins [1/s], copied by scalar loads and stores.
struct SpatialBlock {
  static constexpr std::size_t kSize = 128;  // pairs; the block's 12 arrays, 12 KiB, stay in L1
  double dx[kSize], dy[kSize], dz[kSize], dvx[kSize], dvy[kSize], dvz[kSize];
  double wax[kSize], way[kSize], waz[kSize], wbx[kSize], wby[kSize], wbz[kSize];
  DEMD_NO_VECTORIZE_FN void fill(
      std::size_t n, const uint32_t* __restrict pi, const uint32_t* __restrict pj,
      const double* __restrict x, const double* __restrict y, const double* __restrict z,
      const double* __restrict vx, const double* __restrict vy, const double* __restrict vz,
      const double* __restrict wx, const double* __restrict wy, const double* __restrict wz) {
    DEMD_NO_VECTORIZE_LOOP
    for (std::size_t q = 0; q < n; ++q) {
      const uint32_t a = pi[q], b = pj[q];
      dx[q] = x[b] - x[a]; dy[q] = y[b] - y[a]; dz[q] = z[b] - z[a];
      dvx[q] = vx[b] - vx[a]; dvy[q] = vy[b] - vy[a]; dvz[q] = vz[b] - vz[a];
      wax[q] = wx[a]; way[q] = wy[a]; waz[q] = wz[a];
      wbx[q] = wx[b]; wby[q] = wy[b]; wbz[q] = wz[b];
    }
  }
};

// Stage 2 of the 3D step for the pairs [k0, k1), as planar_pair_pass for the layer: the general
// contact law (eqs. 1-6) of every pair without branches (spatial_contact_select), vectorised, the
// grains' data copied per block of pairs. A pair that is apart gets U = 0 and zero history, force
// and torques. Outputs per pair: fn, the force on j and the torques on i and j, added to the
// grains afterwards in pair order by the caller; the history as the scalar path leaves it, to the
// bit.
template <bool kRolling, bool kMinRadius, bool kTwisting>
void spatial_pair_pass(const LawParams& lp_in, double dt, std::size_t k0, std::size_t k1,
                       const uint32_t* __restrict pi, const uint32_t* __restrict pj,
                       const double* __restrict x, const double* __restrict y, const double* __restrict z,
                       const double* __restrict vx, const double* __restrict vy, const double* __restrict vz,
                       const double* __restrict wx, const double* __restrict wy, const double* __restrict wz,
                       const double* __restrict pra, const double* __restrict prb,
                       const double* __restrict kn, const double* __restrict inv_rmin,
                       double* __restrict fs_x, double* __restrict fs_y, double* __restrict fs_z,
                       double* __restrict m_x, double* __restrict m_y, double* __restrict m_z,
                       double* __restrict m_tw, double* __restrict n_x, double* __restrict n_y,
                       double* __restrict n_z, double* __restrict fn, double* __restrict f_x,
                       double* __restrict f_y, double* __restrict f_z, double* __restrict ti_x,
                       double* __restrict ti_y, double* __restrict ti_z, double* __restrict tj_x,
                       double* __restrict tj_y, double* __restrict tj_z, double& maxov, int64_t& ncont) {
  LawParams lp = lp_in;
  lp.rolling_min_radius = kMinRadius;  // (the twisting moment is the template's kTwisting)
  double mo = maxov;
  int64_t nc = 0;
  alignas(64) SpatialBlock blk;
  for (std::size_t kb = k0; kb < k1; kb += SpatialBlock::kSize) {
    const std::size_t nb = std::min(SpatialBlock::kSize, k1 - kb);
    blk.fill(nb, pi + kb, pj + kb, x, y, z, vx, vy, vz, wx, wy, wz);
#pragma omp simd reduction(max : mo) reduction(+ : nc)
    for (std::size_t q = 0; q < nb; ++q) {
      const std::size_t k = kb + q;
      const double ra = pra[k], rb = prb[k];
      const double dx = blk.dx[q], dy = blk.dy[q], dz = blk.dz[q];
      const double d2 = dx * dx + dy * dy + dz * dz;
      const double rs = ra + rb;
      const double d = std::sqrt(d2);
      const bool c = d < rs;  // touching as in the per-pair loop
      const double inv = 1.0 / d;
      const double U = c ? rs - d : 0.0;
      const double fsx0 = fs_x[k], fsy0 = fs_y[k], fsz0 = fs_z[k];
      const double mx0 = m_x[k], my0 = m_y[k], mz0 = m_z[k], mtw0 = m_tw[k];
      const double nx0 = n_x[k], ny0 = n_y[k], nz0 = n_z[k];
      double fsx = c ? fsx0 : 0.0, fsy = c ? fsy0 : 0.0, fsz = c ? fsz0 : 0.0;
      double mbx = 0.0, mby = 0.0, mbz = 0.0, mtw = 0.0;
      if (kRolling) { mbx = c ? mx0 : 0.0; mby = c ? my0 : 0.0; mbz = c ? mz0 : 0.0; }
      if (kTwisting) mtw = c ? mtw0 : 0.0;
      double npx = c ? nx0 : 0.0, npy = c ? ny0 : 0.0, npz = c ? nz0 : 0.0;
      double fxk, fyk, fzk, tax, tay, taz, tbx, tby, tbz;
      const double fnk = spatial_contact_select<kRolling, kTwisting>(
          lp, lp.tan_mu, kn[k], dx * inv, dy * inv, dz * inv, U, ra, rb, blk.dvx[q], blk.dvy[q],
          blk.dvz[q], blk.wax[q], blk.way[q], blk.waz[q], blk.wbx[q], blk.wby[q], blk.wbz[q], dt,
          fsx, fsy, fsz, mbx, mby, mbz, mtw, npx, npy, npz, fxk, fyk, fzk, tax, tay, taz, tbx, tby, tbz);
      fn[k] = c ? fnk : 0.0;
      // a pair apart has zero history, as in the per-pair loop; without rolling resistance (or
      // twisting) the moments are left as they are while in contact (a state may come from a
      // model with them)
      fs_x[k] = c ? fsx : 0.0; fs_y[k] = c ? fsy : 0.0; fs_z[k] = c ? fsz : 0.0;
      m_x[k] = c ? (kRolling ? mbx : mx0) : 0.0;
      m_y[k] = c ? (kRolling ? mby : my0) : 0.0;
      m_z[k] = c ? (kRolling ? mbz : mz0) : 0.0;
      m_tw[k] = c ? (kTwisting ? mtw : mtw0) : 0.0;
      n_x[k] = c ? npx : 0.0; n_y[k] = c ? npy : 0.0; n_z[k] = c ? npz : 0.0;
      f_x[k] = c ? fxk : 0.0; f_y[k] = c ? fyk : 0.0; f_z[k] = c ? fzk : 0.0;
      ti_x[k] = c ? tax : 0.0; ti_y[k] = c ? tay : 0.0; ti_z[k] = c ? taz : 0.0;
      tj_x[k] = c ? tbx : 0.0; tj_y[k] = c ? tby : 0.0; tj_z[k] = c ? tbz : 0.0;
      mo = std::max(mo, U * inv_rmin[k]);
      nc += c;
    }
  }
  maxov = mo;
  ncont += nc;
}

// Stage 4 of the layer's step for the grains [g0, g1): gravity, Cundall damping (eq. 7) and the
// leapfrog update of the in-plane velocities and positions, without branches so that the
// compiler can vectorise it (the same arithmetic as advance() for each grain). A grain attached to
// a wall keeps the velocity it has, which the caller has set to the wall's (and no spin), and
// keeps the contact force without gravity; a blocked component keeps its velocity. Also the
// largest squared displacement since the last list build.
template <bool kDamping>
void planar_integrate(std::size_t g0, std::size_t g1, double dt, double alpha, double gx, double gy,
                      const double* __restrict mass, const double* __restrict inv_mass,
                      const double* __restrict inv_inertia, const uint8_t* __restrict blocked,
                      const int* __restrict attached_wall, double* __restrict fx,
                      double* __restrict fy, const double* __restrict tz, double* __restrict vx,
                      double* __restrict vy, double* __restrict wz, double* __restrict x,
                      double* __restrict y, double* __restrict rot_z,
                      const double* __restrict x_ref, const double* __restrict y_ref,
                      double& maxd2) {
  double md = maxd2;
  auto step_v = [&](double v, double a, bool fixed) {
    if (kDamping) a = damp_select(a, v, dt, alpha);
    const double nv = v + dt * a;
    return fixed ? v : nv;
  };
#pragma omp simd reduction(max : md)
  for (std::size_t i = g0; i < g1; ++i) {
    const bool att = attached_wall[i] >= 0;
    const double m = mass[i];
    const double fxi = fx[i], fyi = fy[i];
    const double fxg = fxi + m * gx, fyg = fyi + m * gy;
    fx[i] = att ? fxi : fxg;
    fy[i] = att ? fyi : fyg;
    const double im = inv_mass[i], ii = inv_inertia[i];
    const int bl = blocked[i];
    const double nvx = step_v(vx[i], fxg * im, bl & kDofX);
    const double nvy = step_v(vy[i], fyg * im, bl & kDofY);
    const double nwz = step_v(wz[i], tz[i] * ii, bl & kDofRZ);
    // an attached grain's velocity is its wall's, set by the caller (a gather of the wall's
    // velocity here made the loop slower for the few attached grains)
    const double vxi = att ? vx[i] : nvx, vyi = att ? vy[i] : nvy;
    const double wzi = att ? 0.0 : nwz;
    vx[i] = vxi; vy[i] = vyi; wz[i] = wzi;
    const double xi = x[i] + dt * vxi, yi = y[i] + dt * vyi;
    x[i] = xi; y[i] = yi;
    rot_z[i] += dt * wzi;  // accumulated in-plane rotation, not wrapped
    const double ex = xi - x_ref[i], ey = yi - y_ref[i];
    md = std::max(md, ex * ex + ey * ey);
  }
  maxd2 = md;
}

// n steps for any number of threads T (each step as below), with before_step (if any) called
// before each. One thread runs them without an OpenMP region. T threads form one team for the n
// steps: at each step thread 0 alone calls before_step and does the serial stages (1 and 5)
// while the others wait, and the threads meet three times a step at a spinning barrier (before
// the step, inside it, after it). A region per step cost its fork and join, 2.6-2.7 us on this
// machine against 0.03-0.05 us for a barrier (dem_bench_thread_cost sync), about a tenth of the
// seed scene's step on two threads.
//
// One step for any number of threads T. The grains are divided into T contiguous ranges, each
// with the pairs whose i it holds (PairList::part_*, made by partition_pairs), and thread t takes
// range t at every step, so its grains stay in its core's cache (ranges handed out dynamically
// ran slower on two threads than one thread alone here: the data moved between the cores). A
// pair whose j lies in another range (a crossing pair: a few per cent, along the ranges' borders)
// is computed first and stored; after one barrier each thread adds, for each of its grains, the
// stored crossing contributions and then those of its own pairs, straight into the grain's
// accumulators, and integrates its grains. No thread reads or writes another's grains after the
// barrier. A grain's contributions are added in increasing pair index for any division (the
// crossing pairs into a grain have smaller indices than its own), so the result is bitwise the
// same for any thread count; one thread does exactly the same with no crossing pairs.
template <bool kPlanar, bool kRolling, bool kDamping, bool kVec>
void steps_impl(const Model& m, State& s, int64_t n, const StepHook* before_step) {
  const int T = std::min(std::max(1, m.numerics.threads), kMaxThreads);
  const LawParams lp = law_params(m);
  const double alpha = m.numerics.damping;
  PairList& P = s.pairs;
  WallPairList& WP = s.wall_pairs;
  const PairList& pc = s.pairs;
  const double gx = m.gravity[0], gy = m.gravity[1], gz = m.gravity[2];
  int step_S = 0;          // ranges of this step's division
  double step_dt = s.dt;   // this step's time step [s]

  // stage 1 (serial): lists, pair constants and the division, for the coming step
  auto prologue = [&] {
    if (neighbor_lists_stale(m, s)) rebuild_neighbor_lists(m, s);
    // missing (a restored state), or made for another model (a state stepped by another model,
    // or a material changed after finalize_model)
    if (pc.kn.size() != pc.size() || pc.kn_model != m.id || pc.kn_E_c != m.material.E_c ||
        pc.in_k.size() != pc.size() || pc.in_off.size() != m.size() + 1)
      fill_pair_constants(m, s);
    // a new division for a new list or thread count, and every kRebalanceSteps steps to follow
    // the threads' speeds (partition_pairs)
    constexpr int kRebalanceSteps = 200;
    if (pc.part_threads != T || pc.part_pair.empty() || pc.part_pair.back() != pc.size() ||
        pc.part_grain.back() != m.size() || (T > 1 && pc.part_age >= kRebalanceSteps) ||
        (kPlanar && pc.ti_z.size() != pc.size()))  // sized for another model
      partition_pairs(m, s, T);
    // the 3D pass stores the torques of every pair (spatial_pair_pass); partition_pairs sizes
    // them for the crossing pairs of the scalar path only
    if (!kPlanar && kVec && pc.tj_y.size() != pc.size())
      for (auto* v : {&P.ti_x, &P.ti_y, &P.ti_z, &P.tj_x, &P.tj_y, &P.tj_z}) v->resize(pc.size(), 0.0);
    ++s.pairs.part_age;
    step_S = static_cast<int>(pc.part_grain.size()) - 1;
    step_dt = s.dt;
  };

  // the threads' meeting point; a spinning barrier, since the OpenMP one makes a futex system
  // call at every use
  SpinBarrier barrier(T > 1 && T > omp_get_num_procs() ? SpinBarrier::kSpinsShared
                                                       : SpinBarrier::kSpins);
  // the step's body for thread tid of nth; one thread runs it without entering an OpenMP region
  // (whose join also makes a system call). tid and nth are passed in: called directly,
  // omp_get_thread_num() would be that of an enclosing parallel region of the caller's, if any.
  // Its outputs: the thread's largest overlap ratio, its contacts, and the largest squared
  // displacement of its grains since the list build [m^2].
  auto body = [&](int tid, int nth, double& maxov, int64_t& ncont, double& maxd2) {
    const int S = step_S;  // ranges
    const double dt = step_dt;
    // raw pointers to the arrays, private to the thread (no reload through the containers)
    double* __restrict s_x = s.x.data();
    double* __restrict s_y = s.y.data();
    double* __restrict s_z = s.z.data();
    double* __restrict s_vx = s.vx.data();
    double* __restrict s_vy = s.vy.data();
    double* __restrict s_vz = s.vz.data();
    double* __restrict s_wx = s.wx.data();
    double* __restrict s_wy = s.wy.data();
    double* __restrict s_wz = s.wz.data();
    double* __restrict s_fx = s.fx.data();
    double* __restrict s_fy = s.fy.data();
    double* __restrict s_fz = s.fz.data();
    double* __restrict s_tx = s.tx.data();
    double* __restrict s_ty = s.ty.data();
    double* __restrict s_tz = s.tz.data();
    double* __restrict s_qw = s.qw.data();
    double* __restrict s_qx = s.qx.data();
    double* __restrict s_qy = s.qy.data();
    double* __restrict s_qz = s.qz.data();
    double* __restrict s_rot_z = s.rot_z.data();
    double* __restrict s_x_ref = s.x_ref.data();
    double* __restrict s_y_ref = s.y_ref.data();
    double* __restrict s_z_ref = s.z_ref.data();
    double* __restrict p_fn = P.fn.data();
    double* __restrict p_f_x = P.f_x.data();
    double* __restrict p_f_y = P.f_y.data();
    double* __restrict p_f_z = P.f_z.data();
    double* __restrict p_fs_x = P.fs_x.data();
    double* __restrict p_fs_y = P.fs_y.data();
    double* __restrict p_fs_z = P.fs_z.data();
    double* __restrict p_m_x = P.m_x.data();
    double* __restrict p_m_y = P.m_y.data();
    double* __restrict p_m_z = P.m_z.data();
    double* __restrict p_m_tw = P.m_tw.data();
    double* __restrict p_n_x = P.n_x.data();
    double* __restrict p_n_y = P.n_y.data();
    double* __restrict p_n_z = P.n_z.data();
    double* __restrict p_ti_x = P.ti_x.data();
    double* __restrict p_ti_y = P.ti_y.data();
    double* __restrict p_ti_z = P.ti_z.data();
    double* __restrict p_tj_x = P.tj_x.data();
    double* __restrict p_tj_y = P.tj_y.data();
    double* __restrict p_tj_z = P.tj_z.data();
    const double* __restrict p_kn = P.kn.data();
    const double* __restrict p_inv_rmin = P.inv_rmin.data();
    const double* __restrict p_ra = P.ra.data();
    const double* __restrict p_rb = P.rb.data();
    const uint32_t* __restrict p_i = P.i.data();
    const uint32_t* __restrict p_j = P.j.data();
    double* __restrict w_fn = WP.fn.data();
    double* __restrict w_f_x = WP.f_x.data();
    double* __restrict w_f_y = WP.f_y.data();
    double* __restrict w_f_z = WP.f_z.data();
    double* __restrict w_fs_x = WP.fs_x.data();
    double* __restrict w_fs_y = WP.fs_y.data();
    double* __restrict w_fs_z = WP.fs_z.data();
    double* __restrict w_m_x = WP.m_x.data();
    double* __restrict w_m_y = WP.m_y.data();
    double* __restrict w_m_z = WP.m_z.data();
    double* __restrict w_m_tw = WP.m_tw.data();
    double* __restrict w_n_x = WP.n_x.data();
    double* __restrict w_n_y = WP.n_y.data();
    double* __restrict w_n_z = WP.n_z.data();
    const double* __restrict m_radius = m.radius.data();
    const double* __restrict m_mass = m.mass.data();
    const double* __restrict m_inv_mass = m.inv_mass.data();
    const double* __restrict m_inv_inertia = m.inv_inertia.data();
    const uint8_t* __restrict m_blocked = m.blocked.data();
    const int* __restrict m_attached_wall = m.attached_wall.data();
    // stage 2 for pair k (a = i, b = j): the contact law (eqs. 1-6), history updated, the force on
    // b stored on the pair; returns false when the grains are apart (no force, history lost: no
    // tension, eq. 1). The force on b and the torques on a and b are left in f, ta, tb; a crossing
    // pair (kStore) also stores its torques for the other thread.
    auto pair_law = [&](auto store_tag, std::size_t k, uint32_t a, uint32_t b, double f[3], double ta[3],
                        double tb[3], double& maxov_t, int64_t& nc_t) -> bool {
      constexpr bool kStore = decltype(store_tag)::value;
      const double ra = m_radius[a], rb = m_radius[b];
      const double dx = s_x[b] - s_x[a], dy = s_y[b] - s_y[a];
      const double dz = kPlanar ? 0.0 : s_z[b] - s_z[a];
      const double d2 = dx * dx + dy * dy + dz * dz;
      const double rs = ra + rb;
      // touching when the overlap U = rs - d is positive (eq. 1), d < rs, as in the vectorised
      // passes (not d2 < rs^2: sqrt(d2) may round to rs then, a "contact" of zero overlap and no
      // force). The test on the squares spares most pairs apart the square root: above
      // rs^2 (1 + 1e-15) the rounded root cannot fall below rs. A NaN distance is apart (the
      // grain's own NaN is the stability guard's).
      const double d = d2 >= rs * rs * kApartSquares ? rs : std::sqrt(d2);
      if (!(d < rs)) {
        // fn == 0 means the pair was already apart (its history is zero): nothing to reset
        if (p_fn[k] == 0) return false;
        p_fs_x[k] = p_fs_y[k] = p_fs_z[k] = 0;
        p_m_x[k] = p_m_y[k] = p_m_z[k] = p_m_tw[k] = 0;
        p_n_x[k] = p_n_y[k] = p_n_z[k] = 0;
        p_f_x[k] = p_f_y[k] = p_f_z[k] = p_fn[k] = 0;
        if (kStore) p_ti_x[k] = p_ti_y[k] = p_ti_z[k] = p_tj_x[k] = p_tj_y[k] = p_tj_z[k] = 0;
        return false;
      }
      const double inv = 1.0 / d;
      const double U = rs - d;
      maxov_t = std::max(maxov_t, U * p_inv_rmin[k]);
      ++nc_t;
      if (kPlanar) {
        double fx, fy, tza, tzb;
        p_fn[k] = planar_contact_kn<kRolling>(lp, lp.tan_mu, p_kn[k], dx * inv, dy * inv, U, ra, rb,
                                              s_vx[b] - s_vx[a], s_vy[b] - s_vy[a], s_wz[a], s_wz[b],
                                              dt, p_fs_x[k], p_m_z[k], fx, fy, tza, tzb);
        p_f_x[k] = fx; p_f_y[k] = fy;
        f[0] = fx; f[1] = fy; ta[2] = tza; tb[2] = tzb;
        if (kStore) { p_ti_z[k] = tza; p_tj_z[k] = tzb; }
      } else {
        const double nv[3] = {dx * inv, dy * inv, dz * inv};
        const double dv[3] = {s_vx[b] - s_vx[a], s_vy[b] - s_vy[a], s_vz[b] - s_vz[a]};
        const double wa[3] = {s_wx[a], s_wy[a], s_wz[a]}, wb[3] = {s_wx[b], s_wy[b], s_wz[b]};
        double fs[3] = {p_fs_x[k], p_fs_y[k], p_fs_z[k]}, mb[3] = {p_m_x[k], p_m_y[k], p_m_z[k]};
        double npv[3] = {p_n_x[k], p_n_y[k], p_n_z[k]};
        p_fn[k] = spatial_contact<kRolling>(lp, lp.tan_mu, nv, U, ra, rb, dv, wa, wb, dt, fs, mb,
                                            p_m_tw[k], npv, f, ta, tb);
        p_fs_x[k] = fs[0]; p_fs_y[k] = fs[1]; p_fs_z[k] = fs[2];
        p_m_x[k] = mb[0]; p_m_y[k] = mb[1]; p_m_z[k] = mb[2];
        p_n_x[k] = npv[0]; p_n_y[k] = npv[1]; p_n_z[k] = npv[2];
        p_f_x[k] = f[0]; p_f_y[k] = f[1]; p_f_z[k] = f[2];
        if (kStore) {
          p_ti_x[k] = ta[0]; p_ti_y[k] = ta[1]; p_ti_z[k] = ta[2];
          p_tj_x[k] = tb[0]; p_tj_y[k] = tb[1]; p_tj_z[k] = tb[2];
        }
      }
      return true;
    };
    // accumulate a pair's force on b (+f) and a (-f) and the torques
    auto add_a = [&](uint32_t a, const double f[3], const double ta[3]) {
      s_fx[a] -= f[0]; s_fy[a] -= f[1]; s_tz[a] += ta[2];
      if (!kPlanar) { s_fz[a] -= f[2]; s_tx[a] += ta[0]; s_ty[a] += ta[1]; }
    };
    auto add_b = [&](uint32_t b, const double f[3], const double tb[3]) {
      s_fx[b] += f[0]; s_fy[b] += f[1]; s_tz[b] += tb[2];
      if (!kPlanar) { s_fz[b] += f[2]; s_tx[b] += tb[0]; s_ty[b] += tb[1]; }
    };
    // a crossing pair's force on b and torques, as stage 2a stored them
    auto stored = [&](uint32_t k, double f[3], double ta[3], double tb[3]) {
      f[0] = p_f_x[k]; f[1] = p_f_y[k]; f[2] = kPlanar ? 0.0 : p_f_z[k];
      ta[0] = kPlanar ? 0.0 : p_ti_x[k]; ta[1] = kPlanar ? 0.0 : p_ti_y[k]; ta[2] = p_ti_z[k];
      tb[0] = kPlanar ? 0.0 : p_tj_x[k]; tb[1] = kPlanar ? 0.0 : p_tj_y[k]; tb[2] = p_tj_z[k];
    };
    // grain-wall contact k of grain i, added to the grain's sums: the wall is grain "b" with the
    // grain's radius and zero spin
    auto wall_contact = [&](uint32_t k, uint32_t i, double& fx, double& fy, double& fz, double& tx,
                            double& ty, double& tz) {
      const uint32_t w = WP.w[k];
      const Wall& wl = m.walls[w];
      const double ra = m_radius[i];
      const double dist = (s_x[i] - wl.point[0] - s.wall_dx[w]) * wl.normal[0] +
                          (s_y[i] - wl.point[1] - s.wall_dy[w]) * wl.normal[1] +
                          (kPlanar ? 0.0 : (s_z[i] - wl.point[2] - s.wall_dz[w]) * wl.normal[2]);
      bool inside = dist < ra;
      if (inside && wl.extent_axis >= 0) {
        const double c = wl.extent_axis == 0 ? s_x[i] - s.wall_dx[w]
                       : wl.extent_axis == 1 ? s_y[i] - s.wall_dy[w] : s_z[i] - s.wall_dz[w];
        inside = c >= wl.extent_lo && c <= wl.extent_hi;
      }
      if (!inside) {
        if (w_fn[k] == 0) return;  // already apart: history is zero
        w_fs_x[k] = w_fs_y[k] = w_fs_z[k] = 0;
        w_m_x[k] = w_m_y[k] = w_m_z[k] = w_m_tw[k] = 0;
        w_n_x[k] = w_n_y[k] = w_n_z[k] = 0;
        w_f_x[k] = w_f_y[k] = w_f_z[k] = w_fn[k] = 0;
        return;
      }
      const double U = ra - dist;
      maxov = std::max(maxov, U / ra);
      const double tmu = m.wall_tan_mu[w];
      if (kPlanar) {
        double bx, by, ta, tb;
        w_fn[k] = planar_contact_kn<kRolling>(lp, tmu, lp.E_c * ra, -wl.normal[0], -wl.normal[1], U, ra, ra,
                                            s.wall_vx[w] - s_vx[i], s.wall_vy[w] - s_vy[i],
                                            s_wz[i], 0.0, dt, w_fs_x[k], w_m_z[k], bx, by, ta, tb);
        w_f_x[k] = -bx; w_f_y[k] = -by;
        fx -= bx; fy -= by; tz += ta;
      } else {
        const double nv[3] = {-wl.normal[0], -wl.normal[1], -wl.normal[2]};
        const double dv[3] = {s.wall_vx[w] - s_vx[i], s.wall_vy[w] - s_vy[i], s.wall_vz[w] - s_vz[i]};
        const double wa[3] = {s_wx[i], s_wy[i], s_wz[i]}, wb[3] = {0, 0, 0};
        double fs[3] = {w_fs_x[k], w_fs_y[k], w_fs_z[k]}, mb[3] = {w_m_x[k], w_m_y[k], w_m_z[k]};
        double npv[3] = {w_n_x[k], w_n_y[k], w_n_z[k]};
        double f[3], ta[3], tb[3];
        w_fn[k] = spatial_contact<kRolling>(lp, tmu, nv, U, ra, ra, dv, wa, wb, dt, fs, mb,
                                             w_m_tw[k], npv, f, ta, tb);
        w_fs_x[k] = fs[0]; w_fs_y[k] = fs[1]; w_fs_z[k] = fs[2];
        w_m_x[k] = mb[0]; w_m_y[k] = mb[1]; w_m_z[k] = mb[2];
        w_n_x[k] = npv[0]; w_n_y[k] = npv[1]; w_n_z[k] = npv[2];
        w_f_x[k] = -f[0]; w_f_y[k] = -f[1]; w_f_z[k] = -f[2];
        fx -= f[0]; fy -= f[1]; fz -= f[2];
        tx += ta[0]; ty += ta[1]; tz += ta[2];
      }
    };
    const double t_start = S > 1 ? omp_get_wtime() : 0.0;
    // stage 2a: the crossing pairs of the thread's range, stored (then all threads wait); with
    // the vectorised loops, the thread's share of all pairs (PairList::part_pass), by the pass
    for (int t = tid; t < S; t += nth) {
      if constexpr (kPlanar && kVec) {
        auto pass = lp.rolling_min_radius ? &planar_pair_pass<kRolling, true>
                                          : &planar_pair_pass<kRolling, false>;
        pass(lp, dt, P.part_pass[t], P.part_pass[t + 1], p_i, p_j, s_x, s_y, s_vx, s_vy, s_wz,
             p_ra, p_rb, p_kn, p_inv_rmin, p_fs_x, p_m_z, p_fn, p_f_x, p_f_y, p_ti_z, p_tj_z,
             maxov, ncont);
        continue;
      }
      if constexpr (!kPlanar && kVec) {
        // the 3D step likewise: the thread's share of all pairs, by the vectorised pass
        auto pass = lp.rolling_min_radius
                        ? (lp.twisting ? &spatial_pair_pass<kRolling, true, true> : &spatial_pair_pass<kRolling, true, false>)
                        : (lp.twisting ? &spatial_pair_pass<kRolling, false, true> : &spatial_pair_pass<kRolling, false, false>);
        pass(lp, dt, P.part_pass[t], P.part_pass[t + 1], p_i, p_j, s_x, s_y, s_z, s_vx, s_vy, s_vz,
             s_wx, s_wy, s_wz, p_ra, p_rb, p_kn, p_inv_rmin, p_fs_x, p_fs_y, p_fs_z, p_m_x, p_m_y,
             p_m_z, p_m_tw, p_n_x, p_n_y, p_n_z, p_fn, p_f_x, p_f_y, p_f_z, p_ti_x, p_ti_y, p_ti_z,
             p_tj_x, p_tj_y, p_tj_z, maxov, ncont);
        continue;
      }
      for (uint32_t c = P.cross_off[t]; c < P.cross_off[t + 1]; ++c) {
        const uint32_t k = P.cross[c];
        double f[3], ta[3], tb[3];
        pair_law(std::true_type{}, k, p_i[k], p_j[k], f, ta, tb, maxov, ncont);
      }
    }
    const double t_wait = S > 1 ? omp_get_wtime() : 0.0;
    barrier.wait(nth);
    const double t_resume = S > 1 ? omp_get_wtime() : 0.0;
    // stages 2b-4 for the thread's range
    for (int t = tid; t < S; t += nth) {
      const uint32_t g0 = P.part_grain[t], g1 = P.part_grain[t + 1];
      if constexpr (kVec) {
        // stage 2b: each own grain's sum of the pass's forces and torques (in the layer fx, fy
        // and tz only), gathered in pair order: first the pairs into it as j (smaller pair
        // indices, from smaller i, in this range or another), then its own pairs as i
        // (consecutive). The additions and their order are those of the scattering loop below,
        // so the result is the same to the bit, without a store to another grain per pair
        // (whose reload waited on the store).
        const uint32_t* __restrict in_off = P.in_off.data();
        const uint32_t* __restrict in_k = P.in_k.data();
        const uint32_t k1 = P.part_pair[t + 1];
        uint32_t k = P.part_pair[t];
        for (uint32_t g = g0; g < g1; ++g) {
          double fx = 0, fy = 0, fz = 0, tx = 0, ty = 0, tz = 0;
          for (uint32_t e = in_off[g]; e < in_off[g + 1]; ++e) {
            const uint32_t q = in_k[e];
            fx += p_f_x[q]; fy += p_f_y[q]; tz += p_tj_z[q];
            if constexpr (!kPlanar) { fz += p_f_z[q]; tx += p_tj_x[q]; ty += p_tj_y[q]; }
          }
          for (; k < k1 && p_i[k] == g; ++k) {
            fx -= p_f_x[k]; fy -= p_f_y[k]; tz += p_ti_z[k];
            if constexpr (!kPlanar) { fz -= p_f_z[k]; tx += p_ti_x[k]; ty += p_ti_y[k]; }
          }
          s_fx[g] = fx; s_fy[g] = fy; s_tz[g] = tz;
          if constexpr (!kPlanar) { s_fz[g] = fz; s_tx[g] = tx; s_ty[g] = ty; }
        }
      } else {
        // stage 2b: accumulators of the own grains from zero: first the crossing pairs into them
        // (smaller pair indices), then the own pairs in order
        std::fill(s_fx + g0, s_fx + g1, 0.0);
        std::fill(s_fy + g0, s_fy + g1, 0.0);
        std::fill(s_tz + g0, s_tz + g1, 0.0);
        if (!kPlanar) {
          std::fill(s_fz + g0, s_fz + g1, 0.0);
          std::fill(s_tx + g0, s_tx + g1, 0.0);
          std::fill(s_ty + g0, s_ty + g1, 0.0);
        }
        if (S > 1) {
          for (uint32_t i = g0; i < g1; ++i)
            for (uint32_t e = P.cross_in_off[i]; e < P.cross_in_off[i + 1]; ++e) {
              const uint32_t k = P.cross_in[e];
              if (p_fn[k] == 0) continue;
              double f[3], ta[3], tb[3];
              stored(k, f, ta, tb);
              add_b(i, f, tb);
            }
        }
        for (uint32_t k = P.part_pair[t]; k < P.part_pair[t + 1]; ++k) {
          const uint32_t a = p_i[k], b = p_j[k];
          if (b >= g1) {  // crossing: computed in stage 2a, a's share
            if (p_fn[k] == 0) continue;
            double f[3], ta[3], tb[3];
            stored(k, f, ta, tb);
            add_a(a, f, ta);
            continue;
          }
          double f[3], ta[3], tb[3];
          if (!pair_law(std::false_type{}, k, a, b, f, ta, tb, maxov, ncont)) continue;
          add_a(a, f, ta);
          add_b(b, f, tb);
        }
      }

      // stages 3-4: per own grain, wall contacts, integrate
      if constexpr (kPlanar && kVec) {
        for (uint32_t k = WP.off[g0]; k < WP.off[g1]; ++k) {
          const uint32_t i = WP.g[k];
          double fz = 0, tx = 0, ty = 0;
          wall_contact(k, i, s_fx[i], s_fy[i], fz, tx, ty, s_tz[i]);
        }
        // the attached grains of the range (m.attached_grains is sorted) take their wall's velocity
        for (auto it = std::lower_bound(m.attached_grains.begin(), m.attached_grains.end(), g0);
             it != m.attached_grains.end() && *it < g1; ++it) {
          const int w = m_attached_wall[*it];
          s_vx[*it] = s.wall_vx[w]; s_vy[*it] = s.wall_vy[w]; s_wz[*it] = 0;
        }
        planar_integrate<kDamping>(g0, g1, dt, alpha, gx, gy, m_mass, m_inv_mass, m_inv_inertia,
                                   m_blocked, m_attached_wall, s_fx, s_fy, s_tz, s_vx, s_vy, s_wz, s_x, s_y, s_rot_z, s_x_ref,
                                   s_y_ref, maxd2);
        continue;
      }
      for (uint32_t i = g0; i < g1; ++i) {
        double fx = s_fx[i], fy = s_fy[i], tz = s_tz[i], fz = 0, tx = 0, ty = 0;
        if (!kPlanar) { fz = s_fz[i]; tx = s_tx[i]; ty = s_ty[i]; }
        for (uint32_t k = WP.off[i]; k < WP.off[i + 1]; ++k) wall_contact(k, i, fx, fy, fz, tx, ty, tz);
        const int aw = m_attached_wall[i];
        if (aw >= 0) {  // rides rigidly on its wall: contact force recorded, motion prescribed
          s_fx[i] = fx; s_fy[i] = fy; s_fz[i] = fz; s_tx[i] = tx; s_ty[i] = ty; s_tz[i] = tz;
          s_vx[i] = s.wall_vx[aw]; s_vy[i] = s.wall_vy[aw]; s_vz[i] = s.wall_vz[aw];
          s_wx[i] = s_wy[i] = s_wz[i] = 0;
        } else {
          const double mass = m_mass[i];
          fx += mass * gx; fy += mass * gy; fz += mass * gz;
          s_fx[i] = fx; s_fy[i] = fy; s_tz[i] = tz;
          if (!kPlanar) { s_fz[i] = fz; s_tx[i] = tx; s_ty[i] = ty; }  // planar: they stay 0
          const double im = m_inv_mass[i], ii = m_inv_inertia[i];
          const uint8_t bl = m_blocked[i];
          advance<kDamping>(s_vx[i], fx * im, dt, alpha, bl & kDofX);
          advance<kDamping>(s_vy[i], fy * im, dt, alpha, bl & kDofY);
          advance<kDamping>(s_wz[i], tz * ii, dt, alpha, bl & kDofRZ);
          if (!kPlanar) {
            advance<kDamping>(s_vz[i], fz * im, dt, alpha, bl & kDofZ);
            advance<kDamping>(s_wx[i], tx * ii, dt, alpha, bl & kDofRX);
            advance<kDamping>(s_wy[i], ty * ii, dt, alpha, bl & kDofRY);
          }
        }
        // positions to t + dt
        s_x[i] += dt * s_vx[i];
        s_y[i] += dt * s_vy[i];
        if (!kPlanar) {
          s_z[i] += dt * s_vz[i];
          // orientation: q <- exp(w dt / 2) q (exact rotation by the angle |w| dt), renormalised
          const double ox = s_wx[i] * dt, oy = s_wy[i] * dt, oz = s_wz[i] * dt;
          const double ang = std::sqrt(ox * ox + oy * oy + oz * oz);
          if (ang > 0) {
            const double h = 0.5 * ang, sn = std::sin(h) / ang, cs = std::cos(h);
            const double ex = ox * sn, ey = oy * sn, ez = oz * sn;
            const double qw = s_qw[i], qx = s_qx[i], qy = s_qy[i], qz = s_qz[i];
            double rw = cs * qw - ex * qx - ey * qy - ez * qz;
            double rx = cs * qx + ex * qw + ey * qz - ez * qy;
            double ry = cs * qy - ex * qz + ey * qw + ez * qx;
            double rz = cs * qz + ex * qy - ey * qx + ez * qw;
            const double nq = 1.0 / std::sqrt(rw * rw + rx * rx + ry * ry + rz * rz);
            s_qw[i] = rw * nq; s_qx[i] = rx * nq; s_qy[i] = ry * nq; s_qz[i] = rz * nq;
          }
        }
        s_rot_z[i] += dt * s_wz[i];  // accumulated in-plane rotation, not wrapped
        const double ex = s_x[i] - s_x_ref[i], ey = s_y[i] - s_y_ref[i];
        const double ez = kPlanar ? 0.0 : s_z[i] - s_z_ref[i];
        maxd2 = std::max(maxd2, ex * ex + ey * ey + ez * ez);
      }
    }
    // the thread's busy time, for the next division (the wait at the barrier excluded); the
    // vectorised pass has its own division and its own times
    if (S > 1 && tid < static_cast<int>(P.part_busy.size())) {
      if (kVec) {
        P.part_busy_pass[tid] += t_wait - t_start;
        P.part_busy[tid] += omp_get_wtime() - t_resume;
      } else {
        P.part_busy[tid] += (t_wait - t_start) + (omp_get_wtime() - t_resume);
      }
    }
  };

  // stage 5 (serial): wall resultants (fixed order) and wall motion, and the step's sums over the
  // threads (a max and an integer sum: the same for any order)
  auto epilogue = [&](double ov_max, int64_t n_contacts, double d2_max) {
    const double dt = step_dt;
    const std::size_t nw = m.walls.size();
    for (std::size_t w = 0; w < nw; ++w) s.wall_fx[w] = s.wall_fy[w] = s.wall_fz[w] = 0;
    for (std::size_t k = 0; k < WP.size(); ++k) {
      const uint32_t w = WP.w[k];
      s.wall_fx[w] -= WP.f_x[k]; s.wall_fy[w] -= WP.f_y[k]; s.wall_fz[w] -= WP.f_z[k];
    }
    // the attached grains' forces, in order; a run of grains on the same wall (the scene's
    // rows are runs) is summed in registers: the same additions in the same order as one at a
    // time into the wall's sums in memory, which waited on each store (1.05 times on two
    // threads, docs/performance.md)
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
    s.max_disp2 = std::max(s.max_disp2, d2_max);
    s.max_overlap_ratio = ov_max;
    s.contacts = n_contacts;
    s.time += dt;
    ++s.step;
  };

  if (T == 1) {
    for (int64_t q = 0; q < n; ++q) {
      if (before_step) (*before_step)(s);
      prologue();
      double ov = 0, d2 = 0;
      int64_t nc = 0;
      body(0, 1, ov, nc, d2);
      epilogue(ov, nc, d2);
    }
    return;
  }
  // per-thread sums of a step, a cache line each
  struct alignas(64) Sums {
    double ov = 0, d2 = 0;
    int64_t nc = 0;
  };
  Sums sums[kMaxThreads];
  // an exception of thread 0's serial part (a list that cannot grow) ends the run of steps for
  // every thread, and is thrown again after the region (none may leave it)
  std::exception_ptr error;
  bool stop = false;
#pragma omp parallel num_threads(T)
  {
    const int tid = omp_get_thread_num(), nth = omp_get_num_threads();
    for (int64_t q = 0; q < n; ++q) {
      if (tid == 0) {
        try {
          if (before_step) (*before_step)(s);
          prologue();
        } catch (...) {
          error = std::current_exception();
          stop = true;
        }
      }
      barrier.wait(nth);
      if (stop) break;
      Sums& my = sums[tid];
      my = Sums{};
      body(tid, nth, my.ov, my.nc, my.d2);
      barrier.wait(nth);
      if (tid == 0) {
        Sums all;
        for (int t = 0; t < nth; ++t) {
          all.ov = std::max(all.ov, sums[t].ov);
          all.d2 = std::max(all.d2, sums[t].d2);
          all.nc += sums[t].nc;
        }
        epilogue(all.ov, all.nc, all.d2);
      }
    }
  }
  if (error) std::rethrow_exception(error);
}

using StepFn = void (*)(const Model&, State&, int64_t, const StepHook*);

// The step for the model's features; *name its variant, *vector_loops whether it runs the
// vectorised passes.
StepFn select(const Model& m, const char** name, bool* vector_loops = nullptr) {
  const bool planar = m.planar && !g_force_general;
  const bool rolling = m.numerics.rolling;
  const bool damping = m.numerics.damping > 0;
  const bool vec = kVectorLoops && !g_scalar_loops;
  if (vector_loops) *vector_loops = vec;
#define DEM_SEL(P, R, D, NAME)                                                   \
  if (planar == P && rolling == R && damping == D) {                             \
    if (name) *name = NAME;                                                      \
    return vec ? &steps_impl<P, R, D, true> : &steps_impl<P, R, D, false>; \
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

void choose_time_step(const Model& m, State& s) {
  s.dt = m.numerics.dt > 0 ? m.numerics.dt : m.numerics.dt_safety * stable_dt(m, s);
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
