// analysis_chains.cc: grain stresses and force chains (see analysis_chains.h).
#include "core/analysis_chains.h"

#include <cmath>
#include <stdexcept>

namespace dem {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Compressed-sparse adjacency of the contact network (both directions).
struct Adjacency {
  std::vector<int> start, nbr;
  explicit Adjacency(const Frame& f) {
    const std::size_t n = f.size(), nc = f.ci.size();
    start.assign(n + 1, 0);
    for (std::size_t c = 0; c < nc; ++c) {
      ++start[f.ci[c] + 1];
      ++start[f.cj[c] + 1];
    }
    for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
    nbr.resize(start[n]);
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t c = 0; c < nc; ++c) {
      nbr[fill[f.ci[c]]++] = static_cast<int>(f.cj[c]);
      nbr[fill[f.cj[c]]++] = static_cast<int>(f.ci[c]);
    }
  }
};

}  // namespace

std::vector<GrainStress> grain_stresses(const Frame& f, bool per_area) {
  const std::size_t n = f.size(), nc = f.ci.size();
  std::vector<GrainStress> s(n);
  std::vector<double> syx(n, 0.0);
  for (std::size_t c = 0; c < nc; ++c) {
    const uint32_t i = f.ci[c], j = f.cj[c];
    if (i >= n || j >= n) throw std::out_of_range("grain_stresses: contact index out of range");
    const double ex = f.x[j] - f.x[i], ey = f.y[j] - f.y[i];
    const double d = std::hypot(ex, ey);
    if (!(d > 0)) continue;
    const double nx = ex / d, ny = ey / d;
    const double delta = f.r[i] + f.r[j] - d;  // overlap (>= 0 for touching grains)
    const double li = f.r[i] - 0.5 * delta, lj = f.r[j] - 0.5 * delta;
    // grain j: force F = (fx, fy), branch -lj n; grain i: force -F, branch +li n
    const double Fx = f.fx[c], Fy = f.fy[c];
    auto add = [&](uint32_t g, double fx, double fy, double lx, double ly) {
      s[g].sxx += fx * lx;
      s[g].sxy += fx * ly;
      syx[g] += fy * lx;
      s[g].syy += fy * ly;
      ++s[g].contacts;
    };
    add(j, Fx, Fy, -lj * nx, -lj * ny);
    add(i, -Fx, -Fy, li * nx, li * ny);
  }
  for (std::size_t g = 0; g < n; ++g) {
    const double r = f.r[g];
    const double V = per_area ? kPi * r * r : 4.0 / 3.0 * kPi * r * r * r;
    GrainStress& t = s[g];
    const double k = V > 0 ? -1.0 / V : 0.0;  // compression positive
    t.sxx *= k;
    t.syy *= k;
    t.sxy = 0.5 * (t.sxy + syx[g]) * k;
    const double m = 0.5 * (t.sxx + t.syy), q = std::hypot(0.5 * (t.sxx - t.syy), t.sxy);
    t.s1 = m + q;
    t.s2 = m - q;
    double a = 0.5 * std::atan2(2 * t.sxy, t.sxx - t.syy) * 180.0 / kPi;
    if (a <= -90) a += 180;
    t.angle_deg = a;
  }
  return s;
}

ForceChains find_force_chains(const Frame& f, const std::vector<GrainStress>& stress,
                              const ChainParams& p) {
  const std::size_t n = f.size();
  if (stress.size() != n) throw std::invalid_argument("find_force_chains: stress must have n");
  ForceChains out;
  out.chain_of.assign(n, -1);
  out.highly_stressed.assign(n, 0);
  if (n == 0) return out;
  double mean = 0;
  for (const GrainStress& s : stress) mean += s.s1;
  mean /= static_cast<double>(n);
  out.mean_s1 = mean;
  for (std::size_t g = 0; g < n; ++g) out.highly_stressed[g] = stress[g].s1 > mean;

  const Adjacency adj(f);
  const double cosa = std::cos(p.alpha_deg * kPi / 180.0);
  std::vector<double> px(n), py(n);
  for (std::size_t g = 0; g < n; ++g) {
    px[g] = std::cos(stress[g].angle_deg * kPi / 180.0);
    py[g] = std::sin(stress[g].angle_deg * kPi / 180.0);
  }
  // best partner in each sense of the major direction
  std::vector<int> link(2 * n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (!out.highly_stressed[i]) continue;
    for (int s = 0; s < 2; ++s) {
      const double sg = s == 0 ? 1.0 : -1.0;
      double best = cosa;
      for (int k = adj.start[i]; k < adj.start[i + 1]; ++k) {
        const int j = adj.nbr[k];
        if (!out.highly_stressed[j]) continue;
        const double bx = f.x[j] - f.x[i], by = f.y[j] - f.y[i], b = std::hypot(bx, by);
        if (!(b > 0)) continue;
        const double ci = sg * (bx * px[i] + by * py[i]) / b;           // angle to +-p_i
        const double cj = std::fabs(bx * px[j] + by * py[j]) / b;       // angle to p_j's axis
        if (ci > best && cj > cosa) {
          best = ci;
          link[2 * i + s] = j;
        }
      }
    }
  }
  // mutual links: at most 2 per grain
  std::vector<int> nb(2 * n, -1);
  auto mutual = [&](std::size_t i, int j) {
    return j >= 0 && (link[2 * j] == static_cast<int>(i) || link[2 * j + 1] == static_cast<int>(i));
  };
  for (std::size_t i = 0; i < n; ++i)
    for (int s = 0; s < 2; ++s)
      if (mutual(i, link[2 * i + s])) nb[2 * i + s] = link[2 * i + s];
  auto degree = [&](std::size_t i) { return (nb[2 * i] >= 0) + (nb[2 * i + 1] >= 0); };
  // walk paths from their ends, then the remaining cycles
  std::vector<uint8_t> seen(n, 0);
  auto walk = [&](std::size_t start) {
    std::vector<uint32_t> chain;
    int prev = -1, cur = static_cast<int>(start);
    while (cur >= 0 && !seen[cur]) {
      seen[cur] = 1;
      chain.push_back(static_cast<uint32_t>(cur));
      const int a = nb[2 * cur], b = nb[2 * cur + 1];
      const int next = (a >= 0 && a != prev) ? a : ((b >= 0 && b != prev) ? b : -1);
      prev = cur;
      cur = next;
    }
    if (static_cast<int>(chain.size()) >= p.min_grains) {
      const int id = static_cast<int>(out.chains.size());
      for (uint32_t g : chain) out.chain_of[g] = id;
      out.chains.push_back(std::move(chain));
    }
  };
  for (std::size_t i = 0; i < n; ++i)
    if (!seen[i] && degree(i) == 1) walk(i);
  for (std::size_t i = 0; i < n; ++i)
    if (!seen[i] && degree(i) == 2) walk(i);
  out.count = static_cast<int>(out.chains.size());
  for (const auto& c : out.chains) out.grains_in_chains += static_cast<int>(c.size());
  out.mean_length = out.count > 0 ? static_cast<double>(out.grains_in_chains) / out.count : 0.0;
  return out;
}

ForceChains find_force_chains(const Frame& f, const ChainParams& p) {
  return find_force_chains(f, grain_stresses(f), p);
}

StrongContacts strong_contacts(const Frame& f) {
  StrongContacts s;
  const std::size_t nc = f.fn.size();
  s.strong.assign(nc, 0);
  if (nc == 0) return s;
  for (double v : f.fn) s.mean_fn += v;
  s.mean_fn /= static_cast<double>(nc);
  for (std::size_t c = 0; c < nc; ++c)
    if (f.fn[c] > s.mean_fn) {
      s.strong[c] = 1;
      ++s.count;
    }
  return s;
}

}  // namespace dem
