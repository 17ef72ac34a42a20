// analysis_summary.cc: contact counts and the one-call summary (see analysis_summary.h).
#include "core/analysis_summary.h"

#include <cmath>
#include <stdexcept>

namespace dem {

int count_contacts_in(const Frame& f, const Rect& region) {
  int n = 0;
  for (std::size_t c = 0; c < f.ci.size(); ++c) {
    const uint32_t i = f.ci[c], j = f.cj[c];
    const double ex = f.x[j] - f.x[i], ey = f.y[j] - f.y[i], d = std::hypot(ex, ey);
    double px = f.x[i], py = f.y[i];
    if (d > 0) {
      const double l = f.r[i] - 0.5 * (f.r[i] + f.r[j] - d);
      px += l * ex / d;
      py += l * ey / d;
    }
    n += region.contains(px, py);
  }
  return n;
}

int count_grains_in(const Frame& f, const Rect& region) {
  int n = 0;
  for (std::size_t g = 0; g < f.size(); ++g) n += region.contains(f.x[g], f.y[g]);
  return n;
}

AnalysisSummary summarize(const Frame& f, const SummaryParams& p) {
  if (!(p.d50 > 0)) throw std::invalid_argument("summarize: d50 must be > 0");
  AnalysisSummary s;
  s.grains = static_cast<int>(f.size());
  s.contacts = static_cast<int>(f.ci.size());
  s.coordination = s.grains > 0 ? 2.0 * s.contacts / s.grains : 0.0;
  if (p.region.x1 > p.region.x0 && p.region.y1 > p.region.y0) {
    s.contacts_in_region = count_contacts_in(f, p.region);
    s.grains_in_region = count_grains_in(f, p.region);
  }
  const StrongContacts sc = strong_contacts(f);
  s.mean_fn = sc.mean_fn;
  s.strong_contacts = sc.count;
  s.grains_in_shear = count_in_shear(f, p.shear.threshold_deg);
  const Rect b = p.bounds.x1 > p.bounds.x0 ? p.bounds : grain_bounds(f);
  const WindowSpec ws = paper_windows(b, p.d50);
  const Grid wc = rotation_grid(f, ws);
  for (std::size_t k = 0; k < wc.size(); ++k)
    if (wc.counts[k] > 0) s.max_abs_omega_c = std::max(s.max_abs_omega_c, std::fabs(wc.values[k]));
  if (f.layer_depth > 0) {
    const Grid e = void_ratio_grid(f, ws);
    double sum = 0;
    int n = 0;
    for (std::size_t k = 0; k < e.size(); ++k)
      if (e.counts[k] > 0) {
        sum += e.values[k];
        ++n;
      }
    s.mean_void_ratio = n > 0 ? sum / n : 0.0;
  }
  s.zones = find_shear_zones(wc, p.shear);
  const ForceChains fc = find_force_chains(f, p.chains);
  s.chains = fc.count;
  s.mean_chain_length = fc.mean_length;
  VortexParams vp = p.vortex;
  if (!(vp.d50 > 0)) vp.d50 = p.d50;
  if (!(vp.bounds.x1 > vp.bounds.x0)) vp.bounds = b;
  if (f.size() > 0 && f.dx.size() == f.size()) {
    const VortexField vf = find_vortices(f, vp);
    s.vortices = static_cast<int>(vf.vortices.size());
    s.vortices_anticlockwise = vf.count(+1);
  }
  return s;
}

}  // namespace dem
