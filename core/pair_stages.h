// pair_stages.h: stage 2 of the step, the grain-grain contacts (the contact law of the paper,
// eqs. 1-6, in core/contact_law.h), in the two forms the step is compiled with:
//   - the vectorised pass (kVec): the law of every pair without branches, the results stored per
//     pair before the barrier (vectorised_pair_pass of PlanarPassPair or SpatialPassPair), then
//     each grain's sums gathered in pair order (gather_pair_sums); the 3D step of one range
//     instead adds each block's results to the grains while the block is in L1
//     (spatial_pair_pass);
//   - the per-pair loop: the crossing pairs of a range computed and stored first
//     (crossing_pairs), then the range's own pairs added to their grains as they are computed
//     (pair_loop).
// Both add every grain's contributions in increasing pair index, so they give the same state to
// the bit (Specialisation.VectorLoopsMatchScalarLoopsToTheBit), for any division into ranges.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "core/contact_law.h"
#include "core/step_views.h"

namespace dem {

// A pair whose squared centre distance is at least (Ra + Rb)^2 times this is apart for sure (its
// rounded distance cannot be below Ra + Rb): the per-pair loop skips the square root of such pairs
constexpr double kApartSquares = 1.000000000000001;

// The grains' data of a block of consecutive pairs, copied into contiguous arrays by scalar loads
// and stores for the vectorised pass to read in order. The vector gathers that the pass did
// instead (ten per pair) took longer (docs/performance.md). A copy through AVX-512 permutations
// of windows of 16 grains, made for the runs of nearby indices in consecutive pairs, was slower
// still: the j of eight consecutive pairs lie in three or more such runs. The copy is not
// vectorised (that would gather again): GCC's optimize attribute (the compiler of this
// project's Debian toolchain), Clang's loop pragma.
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
// The layer's block: j's position and velocity relative to i's [m, m/s] (the differences the
// pass takes, computed here: fewer stores), and the two spins [1/s].
struct PairBlock {
  static constexpr std::size_t kSize = 128;  // pairs; the block's 6 arrays, 6 KiB, stay in L1
  double dx[kSize], dy[kSize], dvx[kSize], dvy[kSize], wa[kSize], wb[kSize];
  // pairs [0, n) of the block, with indices pi, pj
  DEMD_NO_VECTORIZE_FN void fill(std::size_t n, const uint32_t* __restrict pi,
                                 const uint32_t* __restrict pj, const GrainArrays& g) {
    DEMD_NO_VECTORIZE_LOOP
    for (std::size_t q = 0; q < n; ++q) {
      const uint32_t a = pi[q], b = pj[q];
      dx[q] = g.x[b] - g.x[a]; dy[q] = g.y[b] - g.y[a];
      dvx[q] = g.vx[b] - g.vx[a]; dvy[q] = g.vy[b] - g.vy[a];
      wa[q] = g.wz[a]; wb[q] = g.wz[b];
    }
  }
};
// The layer's block with the pair's inverse reduced mass 1/ma + 1/mb [1/kg], for the normal
// dashpot (planar_contact_kn's kViscous).
struct PairBlockViscous : PairBlock {
  double im[kSize];
  DEMD_NO_VECTORIZE_FN void fill(std::size_t n, const uint32_t* __restrict pi,
                                 const uint32_t* __restrict pj, const GrainArrays& g) {
    PairBlock::fill(n, pi, pj, g);
    DEMD_NO_VECTORIZE_LOOP
    for (std::size_t q = 0; q < n; ++q) im[q] = g.inv_mass[pi[q]] + g.inv_mass[pj[q]];
  }
};
// The 3D step's block, as PairBlock: relative positions and velocities and both spins; and, a
// struct of its own (GCC drops the vectorised form of a loop that writes into the aggregate it
// reads), the pass's torques on i and j, which the grains' sums read from it while it is in L1
// (spatial_pair_pass).
struct SpatialBlock {
  static constexpr std::size_t kSize = 128;  // pairs; the block's 12 arrays, 12 KiB, stay in L1
  double dx[kSize], dy[kSize], dz[kSize], dvx[kSize], dvy[kSize], dvz[kSize];
  double wax[kSize], way[kSize], waz[kSize], wbx[kSize], wby[kSize], wbz[kSize];
  struct Out {
    double tix[kSize], tiy[kSize], tiz[kSize], tjx[kSize], tjy[kSize], tjz[kSize];
  };
  // The grains' positions, velocities and spins packed grain by grain (x, y, z, vx, vy, vz, wx,
  // wy, wz: kState doubles each, pack_state), so that a pair's copy of grain j reads one or two
  // cache lines rather than one line of each of nine arrays.
  static constexpr std::size_t kState = 9;
  // and their sums (fx, fy, fz, tx, ty, tz) in the one-range pass: kSums doubles a grain
  static constexpr std::size_t kSums = 6;
  // pairs [0, n) of the block, with indices pi, pj: from the grains' arrays (the pass of several
  // ranges) or from their packed state st (one range)
  DEMD_NO_VECTORIZE_FN void fill(std::size_t n, const uint32_t* __restrict pi,
                                 const uint32_t* __restrict pj, const GrainArrays& g) {
    const double* const c[kState] = {g.x, g.y, g.z, g.vx, g.vy, g.vz, g.wx, g.wy, g.wz};
    copy(n, pi, pj, [&](uint32_t b, std::size_t m) { return c[m][b]; });
  }
  DEMD_NO_VECTORIZE_FN void fill(std::size_t n, const uint32_t* __restrict pi,
                                 const uint32_t* __restrict pj, const double* __restrict st) {
    copy(n, pi, pj, [=](uint32_t b, std::size_t m) { return st[kState * b + m]; });
  }
  // rd(b, m): component m (x, y, z, vx, vy, vz, wx, wy, wz) of grain b
  template <class Read>
  DEMD_ALWAYS_INLINE void copy(std::size_t n, const uint32_t* __restrict pi,
                               const uint32_t* __restrict pj, Read rd) {
    // grain a's data kept while consecutive pairs share it (a grain's pairs as i are consecutive)
    uint32_t a = UINT32_MAX;
    double xa = 0, ya = 0, za = 0, vxa = 0, vya = 0, vza = 0, wxa = 0, wya = 0, wza = 0;
    DEMD_NO_VECTORIZE_LOOP
    for (std::size_t q = 0; q < n; ++q) {
      if (pi[q] != a) {
        a = pi[q];
        xa = rd(a, 0); ya = rd(a, 1); za = rd(a, 2); vxa = rd(a, 3); vya = rd(a, 4); vza = rd(a, 5);
        wxa = rd(a, 6); wya = rd(a, 7); wza = rd(a, 8);
      }
      const uint32_t b = pj[q];
      dx[q] = rd(b, 0) - xa; dy[q] = rd(b, 1) - ya; dz[q] = rd(b, 2) - za;
      dvx[q] = rd(b, 3) - vxa; dvy[q] = rd(b, 4) - vya; dvz[q] = rd(b, 5) - vza;
      wax[q] = wxa; way[q] = wya; waz[q] = wza;
      wbx[q] = rd(b, 6); wby[q] = rd(b, 7); wbz[q] = rd(b, 8);
    }
  }
  // the packed state of grains [0, n) into st (kState n doubles)
  // (the packing spatial_pair_pass asks of its pair's Block)
  static void pack(std::size_t n, const GrainArrays& g, double* __restrict st) {
    pack_state(n, g, st);
  }
  static void pack_state(std::size_t n, const GrainArrays& g, double* __restrict st) {
    for (std::size_t i = 0; i < n; ++i) {
      double* s = st + kState * i;
      s[0] = g.x[i]; s[1] = g.y[i]; s[2] = g.z[i]; s[3] = g.vx[i]; s[4] = g.vy[i]; s[5] = g.vz[i];
      s[6] = g.wx[i]; s[7] = g.wy[i]; s[8] = g.wz[i];
    }
  }
};

// The pair k (q of its block) of the layer's vectorised pass: the planar law
// (planar_contact_kn), without branches. A pair that is apart gets U = 0 and zero history, hence
// zero force and torques: eq. 1's "no tension" and the loss of its history. Stores fn, the force
// on j (f_x, f_y) and the torques about z on i and j (ti_z, tj_z); returns whether the pair
// touches, and its overlap ratio U / min(Ra, Rb) in `ratio`.
template <bool kRolling, bool kMinRadius_, RollingLaw kLaw = RollingLaw::kIncremental,
          bool kViscous = false>
struct PlanarPassPair {
  using Block = std::conditional_t<kViscous, PairBlockViscous, PairBlock>;
  static constexpr bool kMinRadius = kMinRadius_;
  static DEMD_ALWAYS_INLINE bool eval(const LawParams& lp, double dt, const PairArrays& p,
                                      const Block& blk, std::size_t q, std::size_t k,
                                      double& ratio) {
    const double ra = p.ra[k], rb = p.rb[k];
    const double dx = blk.dx[q], dy = blk.dy[q];
    const double d2 = dx * dx + dy * dy;
    const double rs = ra + rb;
    const double d = std::sqrt(d2);
    const bool c = d < rs;  // touching as in the per-pair loop (a NaN distance is apart)
    const double inv = 1.0 / d;
    const double U = c ? rs - d : 0.0;
    const double ft0 = p.fs_x[k], mz0 = p.m_z[k];
    double t = c ? ft0 : 0.0, mm = c ? mz0 : 0.0;
    double fxk, fyk, ta, tb;
    double im = 0;
    if constexpr (kViscous) im = blk.im[q];
    p.fn[k] = planar_contact_kn<kRolling, kLaw, kViscous>(lp, lp.tan_mu, p.kn[k], dx * inv,
                                                          dy * inv, U, ra, rb, blk.dvx[q],
                                                          blk.dvy[q], blk.wa[q], blk.wb[q], dt, t,
                                                          mm, fxk, fyk, ta, tb, im);
    // a pair apart stores exact zeros (the clamp to [-0, 0] may leave -0.0), so that its history
    // is byte for byte that of the per-pair loop
    p.fs_x[k] = c ? t : 0.0;
    p.m_z[k] = c ? mm : 0.0;
    p.f_x[k] = c ? fxk : 0.0;
    p.f_y[k] = c ? fyk : 0.0;
    p.ti_z[k] = c ? ta : 0.0;
    p.tj_z[k] = c ? tb : 0.0;
    ratio = U * p.inv_rmin[k];
    return c;
  }
};

// A pair of the 3D passes at centre distance d = |(dx, dy, dz)|: whether it touches (d < Ra + Rb
// = rs, as in the per-pair loop; a NaN distance is apart), its overlap U (eq. 1; 0 where apart)
// and 1/d for the normal. A value returned, not written through references: a simd loop gives
// each addressable local an array per lane.
struct PassGap {
  bool c;
  double inv, U;
};
DEMD_ALWAYS_INLINE PassGap pass_gap(double dx, double dy, double dz, double rs) {
  const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
  const bool c = d < rs;
  return {c, 1.0 / d, c ? rs - d : 0.0};
}

// The pair k (q of its block) of the 3D step's vectorised pass, as PlanarPassPair: the general
// law (spatial_contact with Selects). Stores fn, the force on j and the history as the per-pair
// loop leaves them, to the bit, and the torques on i and j: with kStore in the pair's arrays
// (the pass of several ranges, before the barrier: vectorised_pair_pass), else in the block's
// `out` (one range: spatial_pair_pass).
template <bool kRolling, bool kMinRadius_, bool kTwisting,
          RollingLaw kLaw = RollingLaw::kIncremental>
struct SpatialPassPair {
  using Block = SpatialBlock;
  static constexpr bool kMinRadius = kMinRadius_;
  static constexpr bool kTorques = true;  // (spatial_pair_pass adds the block's torques)
  template <bool kStore>
  static DEMD_ALWAYS_INLINE bool eval(const LawParams& lp, double dt, const PairArrays& p,
                                      const Block& blk, Block::Out* out, std::size_t q,
                                      std::size_t k, double& ratio) {
    const double ra = p.ra[k], rb = p.rb[k];
    const double dx = blk.dx[q], dy = blk.dy[q], dz = blk.dz[q];
    const PassGap gap = pass_gap(dx, dy, dz, ra + rb);
    const bool c = gap.c;
    const double inv = gap.inv, U = gap.U;
    const Vec3 fs0 = {p.fs_x[k], p.fs_y[k], p.fs_z[k]};
    const Vec3 np0 = {p.n_x[k], p.n_y[k], p.n_z[k]};
    // a pair apart starts from zero history; the moments only where the law updates them (the
    // others are not read: see below)
    SpatialHistory h;
    h.fs = {c ? fs0.x : 0.0, c ? fs0.y : 0.0, c ? fs0.z : 0.0};
    h.mb = {0.0, 0.0, 0.0};
    if (kRolling) h.mb = {c ? p.m_x[k] : 0.0, c ? p.m_y[k] : 0.0, c ? p.m_z[k] : 0.0};
    h.mtw = kTwisting && c ? p.m_tw[k] : 0.0;
    h.np = {c ? np0.x : 0.0, c ? np0.y : 0.0, c ? np0.z : 0.0};
    SpatialForces o;
    const double fnk = spatial_contact<kRolling, kTwisting, Selects, kLaw>(
        lp, lp.tan_mu, p.kn[k], {dx * inv, dy * inv, dz * inv}, U, ra, rb,
        {blk.dvx[q], blk.dvy[q], blk.dvz[q]}, {blk.wax[q], blk.way[q], blk.waz[q]},
        {blk.wbx[q], blk.wby[q], blk.wbz[q]}, dt, h, o);
    p.fn[k] = c ? fnk : 0.0;
    // a pair apart has zero history, as in the per-pair loop; without rolling resistance (or
    // twisting) the moments are left as they are while in contact (a state may come from a
    // model with them), so they are neither read nor written then: a masked store of zero
    // where the pair is apart (8 or 32 bytes less to move per pair)
    p.fs_x[k] = c ? h.fs.x : 0.0; p.fs_y[k] = c ? h.fs.y : 0.0; p.fs_z[k] = c ? h.fs.z : 0.0;
    if constexpr (kRolling) {
      p.m_x[k] = c ? h.mb.x : 0.0; p.m_y[k] = c ? h.mb.y : 0.0; p.m_z[k] = c ? h.mb.z : 0.0;
    } else if (!c) {
      p.m_x[k] = 0.0; p.m_y[k] = 0.0; p.m_z[k] = 0.0;
    }
    if constexpr (kTwisting) p.m_tw[k] = c ? h.mtw : 0.0;
    else if (!c) p.m_tw[k] = 0.0;
    p.n_x[k] = c ? h.np.x : 0.0; p.n_y[k] = c ? h.np.y : 0.0; p.n_z[k] = c ? h.np.z : 0.0;
    p.f_x[k] = c ? o.f.x : 0.0; p.f_y[k] = c ? o.f.y : 0.0; p.f_z[k] = c ? o.f.z : 0.0;
    if constexpr (kStore) {
      p.ti_x[k] = c ? o.ta.x : 0.0; p.ti_y[k] = c ? o.ta.y : 0.0; p.ti_z[k] = c ? o.ta.z : 0.0;
      p.tj_x[k] = c ? o.tb.x : 0.0; p.tj_y[k] = c ? o.tb.y : 0.0; p.tj_z[k] = c ? o.tb.z : 0.0;
    } else {
      out->tix[q] = c ? o.ta.x : 0.0; out->tiy[q] = c ? o.ta.y : 0.0;
      out->tiz[q] = c ? o.ta.z : 0.0; out->tjx[q] = c ? o.tb.x : 0.0;
      out->tjy[q] = c ? o.tb.y : 0.0; out->tjz[q] = c ? o.tb.z : 0.0;
    }
    ratio = U * p.inv_rmin[k];
    return c;
  }
  // the form vectorised_pair_pass calls: the torques stored per pair
  static DEMD_ALWAYS_INLINE bool eval(const LawParams& lp, double dt, const PairArrays& p,
                                      const Block& blk, std::size_t q, std::size_t k,
                                      double& ratio) {
    return eval<true>(lp, dt, p, blk, nullptr, q, k, ratio);
  }
};

// The 3D step's block for a law without friction and without contact moments (NormalPassPair):
// j's position relative to i's [m], all that the law reads of the grains (no velocity, no spin).
struct NormalBlock {
  static constexpr std::size_t kSize = SpatialBlock::kSize;
  double dx[kSize], dy[kSize], dz[kSize];
  DEMD_NO_VECTORIZE_FN void fill(std::size_t n, const uint32_t* __restrict pi,
                                 const uint32_t* __restrict pj, const GrainArrays& g) {
    DEMD_NO_VECTORIZE_LOOP
    for (std::size_t q = 0; q < n; ++q) {
      const uint32_t a = pi[q], b = pj[q];
      dx[q] = g.x[b] - g.x[a]; dy[q] = g.y[b] - g.y[a]; dz[q] = g.z[b] - g.z[a];
    }
  }
  // the positions of grains [0, n) into st, at their places in SpatialBlock's packed state (the
  // rest of it is not read here)
  static void pack(std::size_t n, const GrainArrays& g, double* __restrict st) {
    constexpr std::size_t kS = SpatialBlock::kState;
    for (std::size_t i = 0; i < n; ++i) {
      st[kS * i] = g.x[i]; st[kS * i + 1] = g.y[i]; st[kS * i + 2] = g.z[i];
    }
  }
  // from the packed state (pack), grain a's position kept while consecutive pairs share it
  DEMD_NO_VECTORIZE_FN void fill(std::size_t n, const uint32_t* __restrict pi,
                                 const uint32_t* __restrict pj, const double* __restrict st) {
    constexpr std::size_t kS = SpatialBlock::kState;
    uint32_t a = UINT32_MAX;
    double xa = 0, ya = 0, za = 0;
    DEMD_NO_VECTORIZE_LOOP
    for (std::size_t q = 0; q < n; ++q) {
      if (pi[q] != a) {
        a = pi[q];
        xa = st[kS * a]; ya = st[kS * a + 1]; za = st[kS * a + 2];
      }
      const double* b = st + kS * pj[q];
      dx[q] = b[0] - xa; dy[q] = b[1] - ya; dz[q] = b[2] - za;
    }
  }
};

// The pair k (q of its block) of the 3D pass where the law has no friction (tan mu = 0: a
// frictionless compaction) and no contact moments (Numerics::rolling off): eq. 1's normal force
// alone. With mu = 0 the cap of eq. 4 holds the tangential spring at zero whatever its increment
// and turn, so spatial_contact's spring, the torques of its tangential force and the grains'
// spins all drop out: the same force and history as SpatialPassPair's but for the signs of
// zeros (in the springs, the forces and the stored torques; a sum from +0 is never -0, so the
// grains' sums are the same to the bit). Two exceptions, of no physical weight: a spring so
// small that its squared length underflows (every component below about 1e-162 N), which the
// general law's cap test leaves in place and this law zeroes, and grains whose centres coincide
// (d = 0), where the general law's torques are not a number and these are zero. Stores fn,
// the force on j, the normal as the previous normal and a zero spring; the moments as
// SpatialPassPair without rolling (left as they are in contact, zero where apart); the torques,
// all zero, in the pair's arrays with kStore (the pass of several ranges) and nowhere otherwise
// (kTorques: the one-range pass adds none).
struct NormalPassPair {
  using Block = NormalBlock;
  static constexpr bool kMinRadius = false;  // (no moment cap)
  static constexpr bool kTorques = false;
  template <bool kStore>
  static DEMD_ALWAYS_INLINE bool eval(const LawParams&, double, const PairArrays& p,
                                      const Block& blk, SpatialBlock::Out*, std::size_t q,
                                      std::size_t k, double& ratio) {
    const double ra = p.ra[k], rb = p.rb[k];
    const double dx = blk.dx[q], dy = blk.dy[q], dz = blk.dz[q];
    const PassGap gap = pass_gap(dx, dy, dz, ra + rb);
    const bool c = gap.c;
    const double inv = gap.inv, U = gap.U;
    const double nx = dx * inv, ny = dy * inv, nz = dz * inv;
    const double fn = p.kn[k] * U;  // eq. 1
    p.fn[k] = c ? fn : 0.0;
    p.fs_x[k] = 0.0; p.fs_y[k] = 0.0; p.fs_z[k] = 0.0;
    if (!c) {
      p.m_x[k] = 0.0; p.m_y[k] = 0.0; p.m_z[k] = 0.0; p.m_tw[k] = 0.0;
    }
    p.n_x[k] = c ? nx : 0.0; p.n_y[k] = c ? ny : 0.0; p.n_z[k] = c ? nz : 0.0;
    p.f_x[k] = c ? fn * nx : 0.0; p.f_y[k] = c ? fn * ny : 0.0; p.f_z[k] = c ? fn * nz : 0.0;
    if constexpr (kStore) {
      p.ti_x[k] = 0.0; p.ti_y[k] = 0.0; p.ti_z[k] = 0.0;
      p.tj_x[k] = 0.0; p.tj_y[k] = 0.0; p.tj_z[k] = 0.0;
    }
    ratio = U * p.inv_rmin[k];
    return c;
  }
  static DEMD_ALWAYS_INLINE bool eval(const LawParams& lp, double dt, const PairArrays& p,
                                      const Block& blk, std::size_t q, std::size_t k,
                                      double& ratio) {
    return eval<true>(lp, dt, p, blk, nullptr, q, k, ratio);
  }
};

// Whether the grains' law without contact moments is eq. 1's normal force alone: no friction
// (NormalPassPair). The step's variant then needs no tangential spring, no spin and no torque.
inline bool normal_law_only(const LawParams& lp) { return lp.tan_mu == 0; }

// The law's constants for a pass, with eq. 6's radius as the pass's constant.
inline LawParams pass_law(LawParams lp, bool min_radius) {
  lp.rolling_min_radius = min_radius;
  return lp;
}

// Stage 2a with the vectorised loops, for the pairs [k0, k1): per block of pairs, the grains'
// data copied (Pair::Block), then Pair::eval of every pair of the block in a loop without
// branches, which the compiler vectorises. The results are stored per pair and added to the
// grains afterwards, in pair order (gather_pair_sums). Pair::kMinRadius is eq. 6's radius as a
// constant, and the twisting moment a template parameter: a flag read inside the loop keeps the
// compiler from vectorising it. Pair::eval is a function of its own, always inlined, so that the
// loop holds no local aggregate (OpenMP gives each addressable local of a simd loop a per-lane
// array, and an aggregate's copies into such arrays do not vectorise).
template <class Pair>
void vectorised_pair_pass(const StepParams prm, const GrainArrays g, const PairArrays p,
                          std::size_t k0, std::size_t k1, StepSums& sums) {
  using Block = typename Pair::Block;
  const LawParams lp = pass_law(prm.law, Pair::kMinRadius);
  const double dt = prm.dt;
  double mo = sums.overlap;
  int64_t nc = 0;
  alignas(64) Block blk;
  for (std::size_t kb = k0; kb < k1; kb += Block::kSize) {
    const std::size_t nb = std::min(Block::kSize, k1 - kb);
    blk.fill(nb, p.i + kb, p.j + kb, g);
    // no pair writes what another reads; the max and the count are the only reductions
#pragma omp simd reduction(max : mo) reduction(+ : nc)
    for (std::size_t q = 0; q < nb; ++q) {
      double ratio;
      nc += Pair::eval(lp, dt, p, blk, q, kb + q, ratio);
      mo = std::max(mo, ratio);
    }
  }
  sums.overlap = mo;
  sums.contacts += nc;
}

// The vectorised pass of the step's variant for the pairs [k0, k1), before the barrier (the
// layer's, and the 3D step's of several ranges), for the law's switches (eq. 6's radius,
// twisting) known only at run time; the moment law's form is the variant's.
template <class V>
void pair_pass(const StepViews& v, std::size_t k0, std::size_t k1, StepSums& sums) {
  constexpr bool kR = V::kRolling;
  constexpr RollingLaw kL = V::kLaw;
  const LawParams& lp = v.prm.law;
  if constexpr (V::kPlanar) {
    // the normal dashpot (numerics.contact_damping) only where the job asks for it
    with_dashpot(lp, [&](auto viscous) {
      constexpr bool kV = decltype(viscous)::value;
      auto pass = lp.rolling_min_radius ? &vectorised_pair_pass<PlanarPassPair<kR, true, kL, kV>>
                                        : &vectorised_pair_pass<PlanarPassPair<kR, false, kL, kV>>;
      pass(v.prm, v.g, v.p, k0, k1, sums);
    });
  } else {
    auto pass = lp.rolling_min_radius
                    ? (lp.twisting ? &vectorised_pair_pass<SpatialPassPair<kR, true, true, kL>>
                                   : &vectorised_pair_pass<SpatialPassPair<kR, true, false, kL>>)
                    : (lp.twisting ? &vectorised_pair_pass<SpatialPassPair<kR, false, true, kL>>
                                   : &vectorised_pair_pass<SpatialPassPair<kR, false, false, kL>>);
    if (!kR && normal_law_only(lp)) pass = &vectorised_pair_pass<NormalPassPair>;
    pass(v.prm, v.g, v.p, k0, k1, sums);
  }
}

// The general law with branches (the per-pair loops and the 3D wall contacts), with the
// twisting moment as the model chose it.
template <bool kRolling, RollingLaw kLaw = RollingLaw::kIncremental>
inline double spatial_contact_branches(const LawParams& lp, double tan_mu, double kn,
                                       const Vec3& n, double U, double ra, double rb,
                                       const Vec3& dv, const Vec3& wa, const Vec3& wb, double dt,
                                       SpatialHistory& h, SpatialForces& o) {
  if (kRolling && lp.twisting)
    return spatial_contact<kRolling, true, Branches, kLaw>(lp, tan_mu, kn, n, U, ra, rb, dv, wa,
                                                           wb, dt, h, o);
  return spatial_contact<kRolling, false, Branches, kLaw>(lp, tan_mu, kn, n, U, ra, rb, dv, wa,
                                                          wb, dt, h, o);
}

// The per-pair loop's law for pair k (a = i, b = j): the history updated and the force on b
// stored; false when the grains are apart (no force, history lost: no tension, eq. 1). The
// force on b and the torques on a and b are left in o (in the layer: f.x, f.y, ta.z, tb.z); a
// crossing pair (kStore) also stores its torques for the other thread.
template <class V, bool kStore>
bool pair_contact(const StepViews& v, std::size_t k, SpatialForces& o, StepSums& sums) {
  const GrainArrays& g = v.g;
  const PairArrays& p = v.p;
  const LawParams& lp = v.prm.law;
  const uint32_t a = p.i[k], b = p.j[k];
  const double ra = g.radius[a], rb = g.radius[b];
  const double dx = g.x[b] - g.x[a], dy = g.y[b] - g.y[a];
  const double dz = V::kPlanar ? 0.0 : g.z[b] - g.z[a];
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
    if (p.fn[k] == 0) return false;
    p.clear(k);
    if (kStore) p.ti_x[k] = p.ti_y[k] = p.ti_z[k] = p.tj_x[k] = p.tj_y[k] = p.tj_z[k] = 0;
    return false;
  }
  const double inv = 1.0 / d;
  const double U = rs - d;
  sums.overlap = std::max(sums.overlap, U * p.inv_rmin[k]);
  ++sums.contacts;
  const double dt = v.prm.dt;
  if constexpr (V::kPlanar) {
    p.fn[k] = with_dashpot(lp, [&](auto viscous) {
      return planar_contact_kn<V::kRolling, V::kLaw, decltype(viscous)::value>(
          lp, lp.tan_mu, p.kn[k], dx * inv, dy * inv, U, ra, rb, g.vx[b] - g.vx[a],
          g.vy[b] - g.vy[a], g.wz[a], g.wz[b], dt, p.fs_x[k], p.m_z[k], o.f.x, o.f.y, o.ta.z,
          o.tb.z, g.inv_mass[a] + g.inv_mass[b]);
    });
    p.f_x[k] = o.f.x; p.f_y[k] = o.f.y;
    if (kStore) { p.ti_z[k] = o.ta.z; p.tj_z[k] = o.tb.z; }
  } else {
    SpatialHistory h{{p.fs_x[k], p.fs_y[k], p.fs_z[k]}, {p.m_x[k], p.m_y[k], p.m_z[k]}, p.m_tw[k],
                     {p.n_x[k], p.n_y[k], p.n_z[k]}};
    p.fn[k] = spatial_contact_branches<V::kRolling, V::kLaw>(
        lp, lp.tan_mu, p.kn[k], {dx * inv, dy * inv, dz * inv}, U, ra, rb,
        {g.vx[b] - g.vx[a], g.vy[b] - g.vy[a], g.vz[b] - g.vz[a]}, {g.wx[a], g.wy[a], g.wz[a]},
        {g.wx[b], g.wy[b], g.wz[b]}, dt, h, o);
    p.fs_x[k] = h.fs.x; p.fs_y[k] = h.fs.y; p.fs_z[k] = h.fs.z;
    p.m_x[k] = h.mb.x; p.m_y[k] = h.mb.y; p.m_z[k] = h.mb.z; p.m_tw[k] = h.mtw;
    p.n_x[k] = h.np.x; p.n_y[k] = h.np.y; p.n_z[k] = h.np.z;
    p.f_x[k] = o.f.x; p.f_y[k] = o.f.y; p.f_z[k] = o.f.z;
    if (kStore) {
      p.ti_x[k] = o.ta.x; p.ti_y[k] = o.ta.y; p.ti_z[k] = o.ta.z;
      p.tj_x[k] = o.tb.x; p.tj_y[k] = o.tb.y; p.tj_z[k] = o.tb.z;
    }
  }
  return true;
}

// A pair's force and torques added to grain a (as i: -f, ta) or b (as j: +f, tb).
template <bool kPlanar>
inline void add_to_i(const GrainArrays& g, uint32_t a, const SpatialForces& o) {
  g.fx[a] -= o.f.x; g.fy[a] -= o.f.y; g.tz[a] += o.ta.z;
  if (!kPlanar) { g.fz[a] -= o.f.z; g.tx[a] += o.ta.x; g.ty[a] += o.ta.y; }
}
template <bool kPlanar>
inline void add_to_j(const GrainArrays& g, uint32_t b, const SpatialForces& o) {
  g.fx[b] += o.f.x; g.fy[b] += o.f.y; g.tz[b] += o.tb.z;
  if (!kPlanar) { g.fz[b] += o.f.z; g.tx[b] += o.tb.x; g.ty[b] += o.tb.y; }
}

// A crossing pair's force on j and torques, as crossing_pairs stored them.
template <bool kPlanar>
inline SpatialForces stored_forces(const PairArrays& p, uint32_t k) {
  SpatialForces o;
  o.f = {p.f_x[k], p.f_y[k], kPlanar ? 0.0 : p.f_z[k]};
  o.ta = {kPlanar ? 0.0 : p.ti_x[k], kPlanar ? 0.0 : p.ti_y[k], p.ti_z[k]};
  o.tb = {kPlanar ? 0.0 : p.tj_x[k], kPlanar ? 0.0 : p.tj_y[k], p.tj_z[k]};
  return o;
}

// Stage 2a of the per-pair loop: the crossing pairs of range t (j in a later range), computed
// and stored with their torques, for j's thread to collect after the barrier.
template <class V>
void crossing_pairs(const StepViews v, int t, StepSums& sums) {
  StepSums acc = sums;
  for (uint32_t c = v.p.cross_off[t]; c < v.p.cross_off[t + 1]; ++c) {
    SpatialForces o;
    pair_contact<V, true>(v, v.p.cross[c], o, acc);
  }
  sums = acc;
}

// Stage 2b of the per-pair loop for range t: the sums of its grains from zero, first the
// crossing pairs into them (smaller pair indices), then its own pairs in order.
template <class V>
void pair_loop(const StepViews v, int t, StepSums& sums) {
  constexpr bool kPlanar = V::kPlanar;
  const GrainArrays& g = v.g;
  const PairArrays& p = v.p;
  const uint32_t g0 = p.part_grain[t], g1 = p.part_grain[t + 1];
  std::fill(g.fx + g0, g.fx + g1, 0.0);
  std::fill(g.fy + g0, g.fy + g1, 0.0);
  std::fill(g.tz + g0, g.tz + g1, 0.0);
  if (!kPlanar) {
    std::fill(g.fz + g0, g.fz + g1, 0.0);
    std::fill(g.tx + g0, g.tx + g1, 0.0);
    std::fill(g.ty + g0, g.ty + g1, 0.0);
  }
  StepSums acc = sums;
  if (v.ranges > 1) {
    for (uint32_t i = g0; i < g1; ++i)
      for (uint32_t e = p.cross_in_off[i]; e < p.cross_in_off[i + 1]; ++e) {
        const uint32_t k = p.cross_in[e];
        if (p.fn[k] == 0) continue;
        add_to_j<kPlanar>(g, i, stored_forces<kPlanar>(p, k));
      }
  }
  for (uint32_t k = p.part_pair[t]; k < p.part_pair[t + 1]; ++k) {
    if (p.j[k] >= g1) {  // crossing: computed in stage 2a, i's share
      if (p.fn[k] == 0) continue;
      add_to_i<kPlanar>(g, p.i[k], stored_forces<kPlanar>(p, k));
      continue;
    }
    SpatialForces o;
    if (!pair_contact<V, false>(v, k, o, acc)) continue;
    add_to_i<kPlanar>(g, p.i[k], o);
    add_to_j<kPlanar>(g, p.j[k], o);
  }
  sums = acc;
}

// Stage 2b with the pass before the barrier (the layer's, and the 3D step's of several ranges)
// for range t: each of its grains' sums of the pass's forces and torques (in the layer fx, fy
// and tz only), gathered in pair order: first the pairs into it as j (smaller pair indices, from
// smaller i, in this range or another), then its own pairs as i (consecutive). The additions
// and their order are those of pair_loop, so the result is the same to the bit, without a store
// to another grain per pair (whose reload waited on the store).
template <class V>
void gather_pair_sums(const StepViews v, int t) {
  const GrainArrays& g = v.g;
  const PairArrays& p = v.p;
  const uint32_t g0 = p.part_grain[t], g1 = p.part_grain[t + 1];
  const uint32_t k1 = p.part_pair[t + 1];
  uint32_t k = p.part_pair[t];
  for (uint32_t i = g0; i < g1; ++i) {
    double fx = 0, fy = 0, fz = 0, tx = 0, ty = 0, tz = 0;
    for (uint32_t e = p.in_off[i]; e < p.in_off[i + 1]; ++e) {
      const uint32_t q = p.in_k[e];
      fx += p.f_x[q]; fy += p.f_y[q]; tz += p.tj_z[q];
      if constexpr (!V::kPlanar) { fz += p.f_z[q]; tx += p.tj_x[q]; ty += p.tj_y[q]; }
    }
    for (; k < k1 && p.i[k] == i; ++k) {
      fx -= p.f_x[k]; fy -= p.f_y[k]; tz += p.ti_z[k];
      if constexpr (!V::kPlanar) { fz -= p.f_z[k]; tx += p.ti_x[k]; ty += p.ti_y[k]; }
    }
    g.fx[i] = fx; g.fy[i] = fy; g.tz[i] = tz;
    if constexpr (!V::kPlanar) { g.fz[i] = fz; g.tx[i] = tx; g.ty[i] = ty; }
  }
}

// Stage 2 of the 3D vectorised step of one range (one thread), after the barrier: the grains'
// sums from zero, then, per block of pairs, the grains' data copied (SpatialBlock), the law of
// every pair in a loop without branches (SpatialPassPair), and each pair's force and torques
// added to its two grains in pair order while the block is in L1: the additions of pair_loop
// (and of gather_pair_sums), in their order, to the bit. A grain's contributions as j come
// first (from pairs of smaller i, hence smaller indices); its own, as i, are consecutive and
// summed in registers from what those left. A pair apart adds its zeros (pair_loop skips it: the
// same sums, since a sum from +0 is never -0). With several ranges the pass runs before the
// barrier instead (pair_pass, gather_pair_sums): a range's pairs into another range, which
// only that range's thread may add, are most of them where the grains are numbered at random.
template <class Pair>
void spatial_pair_pass(const StepParams prm, const GrainArrays g, const PairArrays p,
                       const PassScratch scratch, std::size_t n, std::size_t np, StepSums& sums) {
  const LawParams lp = pass_law(prm.law, Pair::kMinRadius);
  const double dt = prm.dt;
  double mo = sums.overlap;
  int64_t nc = 0;
  // the grains' state packed (SpatialBlock::pack_state; the pair's Block packs what it reads)
  // and their sums (SpatialBlock::kSums doubles a grain) added packed too, one or two cache lines
  // a grain rather than six, then copied into the grains' arrays: the same additions in the same
  // order. Both live in the state (State::pass_state, pass_sums: sized by prepare_step)
  constexpr std::size_t kSums = SpatialBlock::kSums;
  const double* state = scratch.state;
  double* __restrict sum = scratch.sums;
  std::fill(sum, sum + kSums * n, 0.0);
  Pair::Block::pack(n, g, scratch.state);
  alignas(64) typename Pair::Block blk;
  alignas(64) SpatialBlock::Out out;
  uint32_t a = 0;  // the i of the pairs being added, with its sums so far
  double fx = 0, fy = 0, fz = 0, tx = 0, ty = 0, tz = 0;
  bool open = false;
  auto close = [&] {
    if (!open) return;
    double* s = sum + kSums * a;
    s[0] = fx; s[1] = fy; s[2] = fz; s[3] = tx; s[4] = ty; s[5] = tz;
  };
  for (std::size_t kb = 0; kb < np; kb += SpatialBlock::kSize) {
    const std::size_t nb = std::min(SpatialBlock::kSize, np - kb);
    blk.fill(nb, p.i + kb, p.j + kb, state);
#pragma omp simd reduction(max : mo) reduction(+ : nc)
    for (std::size_t q = 0; q < nb; ++q) {
      double ratio;
      nc += Pair::template eval<false>(lp, dt, p, blk, &out, q, kb + q, ratio);
      mo = std::max(mo, ratio);
    }
    for (std::size_t q = 0; q < nb; ++q) {
      const std::size_t k = kb + q;
      const uint32_t i = p.i[k], j = p.j[k];
      if (!open || i != a) {
        close();
        a = i;
        open = true;
        const double* s = sum + kSums * a;
        fx = s[0]; fy = s[1]; fz = s[2]; tx = s[3]; ty = s[4]; tz = s[5];
      }
      const double px = p.f_x[k], py = p.f_y[k], pz = p.f_z[k];
      fx -= px; fy -= py; fz -= pz;
      if constexpr (Pair::kTorques) { tx += out.tix[q]; ty += out.tiy[q]; tz += out.tiz[q]; }
      double* s = sum + kSums * j;
      s[0] += px; s[1] += py; s[2] += pz;
      if constexpr (Pair::kTorques) { s[3] += out.tjx[q]; s[4] += out.tjy[q]; s[5] += out.tjz[q]; }
    }
  }
  close();
  for (std::size_t i = 0; i < n; ++i) {
    const double* s = sum + kSums * i;
    g.fx[i] = s[0]; g.fy[i] = s[1]; g.fz[i] = s[2]; g.tx[i] = s[3]; g.ty[i] = s[4]; g.tz[i] = s[5];
  }
  sums.overlap = mo;
  sums.contacts += nc;
}

// The 3D step's pairs of one range, for the law's switches known only at run time (eq. 6's
// radius, twisting); the moment law's form is the variant's.
template <class V>
void spatial_pairs(const StepViews& v, StepSums& sums) {
  constexpr bool kR = V::kRolling;
  constexpr RollingLaw kL = V::kLaw;
  const LawParams& lp = v.prm.law;
  auto pass = lp.rolling_min_radius
                  ? (lp.twisting ? &spatial_pair_pass<SpatialPassPair<kR, true, true, kL>>
                                 : &spatial_pair_pass<SpatialPassPair<kR, true, false, kL>>)
                  : (lp.twisting ? &spatial_pair_pass<SpatialPassPair<kR, false, true, kL>>
                                 : &spatial_pair_pass<SpatialPassPair<kR, false, false, kL>>);
  if (!kR && normal_law_only(lp)) pass = &spatial_pair_pass<NormalPassPair>;
  pass(v.prm, v.g, v.p, v.scratch, v.p.part_grain[1], v.p.part_pair[1], sums);
}

}  // namespace dem
