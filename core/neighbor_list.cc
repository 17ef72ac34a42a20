// neighbor_list.cc: cell-grid Verlet list construction with history carry-over.
#include "core/neighbor_list.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace dem {
namespace {

// Scratch buffers kept between rebuilds (one per thread of the caller; rebuild runs serially).
struct Grid {
  int n[3] = {1, 1, 1};
  double lo[3] = {0, 0, 0};
  double inv_cell = 1;
  std::vector<uint32_t> cell_start, order, cell_of;
  // the grains in cell order (order[k] is grain k's index): positions [m], radii [m] and whether
  // the grain is prescribed (attached to a wall or blocked in every component), so that the scan
  // of a cell reads consecutive entries rather than gathering them from the grains' arrays
  std::vector<double> cx, cy, cz, cr;
  std::vector<uint8_t> cfixed;
};
thread_local Grid g_grid;
thread_local std::vector<uint32_t> g_tmp;
thread_local std::vector<double> g_cost;
thread_local PairList g_old;
thread_local WallPairList g_old_w;

inline int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

template <class L>
void resize_history(L& p, std::size_t n) {
  for (auto* v : {&p.fs_x, &p.fs_y, &p.fs_z, &p.m_x, &p.m_y, &p.m_z, &p.m_tw, &p.n_x, &p.n_y,
                  &p.n_z, &p.f_x, &p.f_y, &p.f_z, &p.fn})
    v->assign(n, 0.0);
}

// copies history entry a of `from` into entry b of `to`
template <class L>
inline void copy_history(const L& from, std::size_t a, L& to, std::size_t b) {
  to.fs_x[b] = from.fs_x[a]; to.fs_y[b] = from.fs_y[a]; to.fs_z[b] = from.fs_z[a];
  to.m_x[b] = from.m_x[a];   to.m_y[b] = from.m_y[a];   to.m_z[b] = from.m_z[a];
  to.m_tw[b] = from.m_tw[a];
  to.n_x[b] = from.n_x[a];   to.n_y[b] = from.n_y[a];   to.n_z[b] = from.n_z[a];
  to.fn[b] = from.fn[a];
}

void build_pairs(const Model& m, State& s) {
  const std::size_t n = m.size();
  Grid& g = g_grid;
  const double cell = 2.0 * m.r_max + s.skin;
  g.inv_cell = 1.0 / cell;
  // the grid spans the grains' bounding box (not the whole domain, which may be huge), with at
  // most ~4 cells per grain so that a sparse gas does not allocate a vast empty grid
  const double* pos[3] = {s.x.data(), s.y.data(), s.z.data()};
  double blo[3], bhi[3];
  for (int k = 0; k < 3; ++k) {
    blo[k] = n ? *std::min_element(pos[k], pos[k] + n) : 0;
    bhi[k] = n ? *std::max_element(pos[k], pos[k] + n) : 0;
  }
  for (;;) {
    double cells = 1;
    for (int k = 0; k < 3; ++k) cells *= std::floor((bhi[k] - blo[k]) * g.inv_cell) + 1;
    if (cells <= 4.0 * static_cast<double>(n) + 64) break;
    g.inv_cell *= 0.5;
  }
  std::size_t ncell = 1;
  for (int k = 0; k < 3; ++k) {
    g.lo[k] = blo[k];
    g.n[k] = static_cast<int>(std::floor((bhi[k] - blo[k]) * g.inv_cell)) + 1;
    ncell *= static_cast<std::size_t>(g.n[k]);
  }
  // counting sort of grains by cell
  g.cell_of.resize(n);
  g.cell_start.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    for (int k = 0; k < 3; ++k)
      c[k] = clampi(static_cast<int>(std::floor((pos[k][i] - g.lo[k]) * g.inv_cell)), 0, g.n[k] - 1);
    const uint32_t id = static_cast<uint32_t>((c[2] * g.n[1] + c[1]) * g.n[0] + c[0]);
    g.cell_of[i] = id;
    ++g.cell_start[id + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) g.cell_start[c + 1] += g.cell_start[c];
  g.order.resize(n);
  {
    g_tmp.assign(g.cell_start.begin(), g.cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) g.order[g_tmp[g.cell_of[i]]++] = static_cast<uint32_t>(i);
  }

  // a prescribed grain: attached to a wall or blocked in every component
  auto prescribed = [&](std::size_t j) { return m.attached_wall[j] >= 0 || m.blocked[j] == kDofAll; };
  g.cx.resize(n); g.cy.resize(n); g.cz.resize(n); g.cr.resize(n); g.cfixed.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const uint32_t j = g.order[k];
    g.cx[k] = s.x[j]; g.cy[k] = s.y[j]; g.cz[k] = s.z[j]; g.cr[k] = m.radius[j];
    g.cfixed[k] = prescribed(j);
  }

  // keep the old list for history transfer
  std::swap(g_old, s.pairs);
  PairList& p = s.pairs;
  p.i.clear();
  p.j.clear();
  std::vector<uint32_t> cand;
  cand.reserve(64);
  const double skin = s.skin;
  const double *__restrict cx = g.cx.data(), *__restrict cy = g.cy.data(),
                           *__restrict cz = g.cz.data(), *__restrict cr = g.cr.data();
  const uint8_t* __restrict cfixed = g.cfixed.data();
  const uint32_t *__restrict order = g.order.data(), *__restrict start = g.cell_start.data();
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t ci = g.cell_of[i];
    const int ix = static_cast<int>(ci % nx);
    const int iy = static_cast<int>((ci / nx) % ny);
    const int iz = static_cast<int>(ci / (static_cast<uint32_t>(nx) * ny));
    const bool fixed_i = prescribed(i);
    const double xi = s.x[i], yi = s.y[i], zi = s.z[i], ri = m.radius[i] + skin;
    cand.clear();
    for (int z = std::max(iz - 1, 0); z <= std::min(iz + 1, nz - 1); ++z)
      for (int y = std::max(iy - 1, 0); y <= std::min(iy + 1, ny - 1); ++y) {
        // the cells x - 1 .. x + 1 of a row are consecutive: one run of grains
        const uint32_t row = static_cast<uint32_t>((z * ny + y) * nx);
        const uint32_t k0 = start[row + std::max(ix - 1, 0)];
        const uint32_t k1 = start[row + std::min(ix + 1, nx - 1) + 1];
        for (uint32_t k = k0; k < k1; ++k) {
          const double ddx = cx[k] - xi, ddy = cy[k] - yi, ddz = cz[k] - zi;
          const double cut = ri + cr[k];
          if (ddx * ddx + ddy * ddy + ddz * ddz >= cut * cut) continue;
          const uint32_t j = order[k];
          // each pair once (i < j); two prescribed grains never interact
          if (j <= i || (fixed_i && cfixed[k])) continue;
          cand.push_back(j);
        }
      }
    std::sort(cand.begin(), cand.end());
    for (uint32_t j : cand) {
      p.i.push_back(static_cast<uint32_t>(i));
      p.j.push_back(j);
    }
  }
  const std::size_t np = p.i.size();
  resize_history(p, np);
  // history carry-over: both lists are sorted by (i, j), so one merge pass suffices
  {
    std::size_t a = 0;
    const std::size_t na = g_old.i.size();
    for (std::size_t b = 0; b < np && a < na; ++b) {
      while (a < na && (g_old.i[a] < p.i[b] || (g_old.i[a] == p.i[b] && g_old.j[a] < p.j[b]))) ++a;
      if (a < na && g_old.i[a] == p.i[b] && g_old.j[a] == p.j[b]) copy_history(g_old, a, p, b);
    }
  }
  // the threads' division is made for this list by the step, from the threads' speeds so far
  p.part_threads = 0;
  p.part_share = g_old.part_share;
  p.part_busy = g_old.part_busy;
  p.part_share_pass = g_old.part_share_pass;
  p.part_busy_pass = g_old.part_busy_pass;
  for (auto* v : {&p.ti_x, &p.ti_y, &p.ti_z, &p.tj_x, &p.tj_y, &p.tj_z}) v->clear();
}

void build_wall_pairs(const Model& m, State& s) {
  const std::size_t n = m.size();
  std::swap(g_old_w, s.wall_pairs);
  WallPairList& p = s.wall_pairs;
  p.g.clear();
  p.w.clear();
  p.off.assign(n + 1, 0);
  const std::size_t nw = m.walls.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (m.attached_wall[i] >= 0) {  // attached grains ride on their wall and touch no wall
      p.off[i + 1] = static_cast<uint32_t>(p.g.size());
      continue;
    }
    for (std::size_t w = 0; w < nw; ++w) {
      const Wall& wl = m.walls[w];
      const double px = wl.point[0] + s.wall_dx[w], py = wl.point[1] + s.wall_dy[w],
                   pz = wl.point[2] + s.wall_dz[w];
      const double dist = (s.x[i] - px) * wl.normal[0] + (s.y[i] - py) * wl.normal[1] +
                          (s.z[i] - pz) * wl.normal[2];
      if (dist > m.radius[i] + s.skin || dist < -m.radius[i]) continue;
      if (wl.extent_axis >= 0) {
        const double c = (wl.extent_axis == 0 ? s.x[i] - s.wall_dx[w]
                          : wl.extent_axis == 1 ? s.y[i] - s.wall_dy[w] : s.z[i] - s.wall_dz[w]);
        if (c < wl.extent_lo - s.skin || c > wl.extent_hi + s.skin) continue;
      }
      p.g.push_back(static_cast<uint32_t>(i));
      p.w.push_back(static_cast<uint32_t>(w));
    }
    p.off[i + 1] = static_cast<uint32_t>(p.g.size());
  }
  const std::size_t np = p.g.size();
  resize_history(p, np);
  std::size_t a = 0;
  const std::size_t na = g_old_w.g.size();
  for (std::size_t b = 0; b < np && a < na; ++b) {
    while (a < na && (g_old_w.g[a] < p.g[b] || (g_old_w.g[a] == p.g[b] && g_old_w.w[a] < p.w[b]))) ++a;
    if (a < na && g_old_w.g[a] == p.g[b] && g_old_w.w[a] == p.w[b]) copy_history(g_old_w, a, p, b);
  }
}

}  // namespace

void set_skin(const Model& m, State& s, double skin) {
  s.skin = skin;
  rebuild_neighbor_lists(m, s);
}

double quasi_static_skin(const Model& m) {
  return m.numerics.skin > 0 ? m.numerics.skin : 0.1 * m.r_mean;
}

void rebuild_neighbor_lists(const Model& m, State& s) {
  if (s.skin <= 0) s.skin = m.numerics.skin > 0 ? m.numerics.skin : 0.3 * m.r_mean;
  build_pairs(m, s);
  fill_pair_constants(m, s);
  build_wall_pairs(m, s);
  s.x_ref = s.x;
  s.y_ref = s.y;
  s.z_ref = s.z;
  const std::size_t nw = m.walls.size();
  s.wall_ref.resize(3 * nw);
  for (std::size_t w = 0; w < nw; ++w) {
    s.wall_ref[3 * w] = s.wall_dx[w];
    s.wall_ref[3 * w + 1] = s.wall_dy[w];
    s.wall_ref[3 * w + 2] = s.wall_dz[w];
  }
  s.max_disp2 = 0;
  ++s.rebuilds;
}

void fill_pair_constants(const Model& m, State& s) {
  PairList& P = s.pairs;
  const std::size_t np = P.size();
  P.kn.resize(np);
  P.inv_rmin.resize(np);
  P.ra.resize(np);
  P.rb.resize(np);
  P.kn_E_c = m.material.E_c;
  P.kn_model = m.id;
  for (std::size_t k = 0; k < np; ++k) {
    const double ra = m.radius[P.i[k]], rb = m.radius[P.j[k]];
    P.kn[k] = m.material.E_c * 2.0 * ra * rb / (ra + rb);  // eq. 3, as in contact_law.h
    P.inv_rmin[k] = 1.0 / std::min(ra, rb);
    P.ra[k] = ra;
    P.rb[k] = rb;
  }
  // the pairs into each grain as j, by a counting sort on j (stable: ascending k per grain)
  const std::size_t n = m.size();
  P.in_off.assign(n + 1, 0);
  P.in_k.resize(np);
  for (std::size_t k = 0; k < np; ++k) ++P.in_off[P.j[k] + 1];
  for (std::size_t g = 0; g < n; ++g) P.in_off[g + 1] += P.in_off[g];
  g_tmp.assign(P.in_off.begin(), P.in_off.end() - 1);
  for (std::size_t k = 0; k < np; ++k) P.in_k[g_tmp[P.j[k]]++] = static_cast<uint32_t>(k);
}

namespace {

// Each thread's share of the work for the next division: equal at first, then in proportion to
// the speed its last share was done at (share / busy time since the last division), half-way
// from the old shares to damp the noise.
std::vector<double> adapt_shares(const std::vector<double>& old_share, const std::vector<double>& busy, int T) {
  std::vector<double> share(T, 1.0 / T);
  if (static_cast<int>(old_share.size()) != T || static_cast<int>(busy.size()) != T) return share;
  double sum = 0;
  std::vector<double> speed(T, 0.0);
  for (int t = 0; t < T; ++t) {
    if (!(busy[t] > 0 && old_share[t] > 0)) return share;
    speed[t] = old_share[t] / busy[t];
    sum += speed[t];
  }
  if (!(sum > 0)) return share;
  for (int t = 0; t < T; ++t)
    share[t] = std::min(0.8, std::max(0.2 / T, 0.5 * old_share[t] + 0.5 * speed[t] / sum));
  double tot = 0;
  for (double v : share) tot += v;
  for (double& v : share) v /= tot;
  return share;
}

}  // namespace

void partition_pairs(const Model& m, State& s, int threads) {
  PairList& P = s.pairs;
  const std::size_t n = m.size(), np = P.size();
  P.part_threads = std::max(1, threads);
  const int T = P.part_threads;
  // each thread's share of the estimated cost (adapt_shares). The cores of a virtual machine
  // need not run at the same speed, and ours drift apart for minutes at a time
  // (bench/core_speeds.sh); a fixed equal share makes the faster wait for the slower at every
  // step.
  // One thread keeps the shares and busy times of the last division for several threads, so
  // that a return to them (the runner switches counts: api/thread_chooser.h) starts from what
  // they had learnt rather than from equal shares.
  std::vector<double> share, share_pass;
  if (T > 1) {
    share = adapt_shares(P.part_share, P.part_busy, T);
    P.part_share = share;
    P.part_busy.assign(T, 0.0);
    // the pass: shares of the pair count, following the threads' speeds in the pass alone
    share_pass = adapt_shares(P.part_share_pass, P.part_busy_pass, T);
    P.part_share_pass = share_pass;
    P.part_busy_pass.assign(T, 0.0);
  }
  P.part_pass.assign(T + 1, 0);
  P.part_pass[T] = static_cast<uint32_t>(np);
  double cum_pass = 0;
  for (int t = 1; t < T; ++t) {
    cum_pass += share_pass[t - 1];
    P.part_pass[t] = std::max(P.part_pass[t - 1],
                              std::min(static_cast<uint32_t>(np), static_cast<uint32_t>(np * cum_pass + 0.5)));
  }
  P.part_grain.assign(T + 1, 0);
  P.part_pair.assign(T + 1, 0);
  P.part_grain[T] = static_cast<uint32_t>(n);
  P.part_pair[T] = static_cast<uint32_t>(np);
  if (T > 1) {
    // equal shares of an estimated cost, in units of a pair that is apart (a distance test): a
    // grain's integration and wall contacts 3, a pair in contact 2 in the layer and 6 in 3D (the
    // contact law). A split by pair count alone gives the thread holding the lower, denser part
    // of a settled body (more pairs in contact) the larger share of the work.
    const double c_grain = 3.0, c_contact = m.planar ? 2.0 : 6.0;
    std::vector<double>& w = g_cost;
    w.assign(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) w[i + 1] = c_grain;
    for (std::size_t k = 0; k < np; ++k) w[P.i[k] + 1] += P.fn.size() == np && P.fn[k] > 0 ? c_contact : 1.0;
    for (std::size_t i = 0; i < n; ++i) w[i + 1] += w[i];
    double cum = 0;
    for (int t = 1; t < T; ++t) {
      cum += share[t - 1];
      const double target = w[n] * cum;
      uint32_t g = static_cast<uint32_t>(std::lower_bound(w.begin(), w.end(), target) - w.begin());
      g = std::min<uint32_t>(std::max(g, P.part_grain[t - 1]), static_cast<uint32_t>(n));
      P.part_grain[t] = g;
      P.part_pair[t] = static_cast<uint32_t>(std::lower_bound(P.i.begin(), P.i.end(), g) - P.i.begin());
    }
  }
  P.cross.clear();
  P.cross_off.assign(T + 1, 0);
  for (int t = 0; t < T; ++t) {
    for (uint32_t k = P.part_pair[t]; k < P.part_pair[t + 1]; ++k)
      if (P.j[k] >= P.part_grain[t + 1]) P.cross.push_back(k);
    P.cross_off[t + 1] = static_cast<uint32_t>(P.cross.size());
  }
  P.cross_in_off.assign(T > 1 ? n + 1 : 0, 0);
  P.cross_in.resize(P.cross.size());
  // the crossing torques need no clearing: they are read only for a pair in contact, whose
  // torques stage 2a has just stored
  for (auto* v : {&P.ti_x, &P.ti_y, &P.tj_x, &P.tj_y}) v->resize(T > 1 ? np : 0, 0.0);
  // the layer's step stores the torques about z of every pair (core/pair_stages.h, PlanarPassPair)
  for (auto* v : {&P.ti_z, &P.tj_z}) v->resize(T > 1 || m.planar ? np : 0, 0.0);
  P.part_age = 0;
  if (T == 1) return;
  for (uint32_t k : P.cross) ++P.cross_in_off[P.j[k] + 1];
  for (std::size_t i = 0; i < n; ++i) P.cross_in_off[i + 1] += P.cross_in_off[i];
  g_tmp.assign(P.cross_in_off.begin(), P.cross_in_off.end() - 1);
  for (uint32_t k : P.cross) P.cross_in[g_tmp[P.j[k]]++] = k;  // ascending k per grain
}

bool neighbor_lists_stale(const Model& m, const State& s) {
  if (!(s.max_disp2 < 1e300)) return true;  // never built (or non-finite)
  const double d = std::sqrt(s.max_disp2);
  if (2.0 * d > s.skin) return true;
  double wmax = 0;
  const std::size_t nw = m.walls.size();
  if (s.wall_ref.size() != 3 * nw) return true;
  for (std::size_t w = 0; w < nw; ++w) {
    const double ax = s.wall_dx[w] - s.wall_ref[3 * w], ay = s.wall_dy[w] - s.wall_ref[3 * w + 1],
                 az = s.wall_dz[w] - s.wall_ref[3 * w + 2];
    wmax = std::max(wmax, std::sqrt(ax * ax + ay * ay + az * az));
  }
  return d + wmax > s.skin;
}

}  // namespace dem
