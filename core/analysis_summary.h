// analysis_summary.h: contact counts in a region and a one-call summary of a frame's
// micro-structure (the paper's section 3 numbers: contact counts of the whole body and of the
// zoomed region of Fig. 7B, shear-zone inclinations and thickness, force chains, vortices).
#pragma once
#include "core/analysis_chains.h"
#include "core/analysis_grid.h"
#include "core/analysis_shear.h"
#include "core/analysis_vortex.h"
#include "core/frame.h"

namespace dem {

// Contacts whose contact point (on the line of centres, at r_i - delta/2 from grain ci) lies in
// the half-open rectangle [x0, x1) x [y0, y1).
int count_contacts_in(const Frame& f, const Rect& region);
// Grains whose centre lies in the region.
int count_grains_in(const Frame& f, const Rect& region);

struct SummaryParams {
  double d50 = 0;            // mean grain diameter [m] (> 0); windows 5 d50, stride d50
  Rect bounds;               // window/vortex region [m]; empty: grain_bounds(frame)
  Rect region;               // optional zoom region for contact counts (empty: not counted)
  ShearZoneParams shear;     // wall position, threshold
  ChainParams chains;
  VortexParams vortex;       // d50 and bounds filled from above when left 0/empty
};

struct AnalysisSummary {
  int grains = 0, contacts = 0;
  int contacts_in_region = 0, grains_in_region = 0;
  double coordination = 0;   // 2 contacts / grains [-]
  double mean_fn = 0;        // [N]
  int strong_contacts = 0;   // fn > mean
  int grains_in_shear = 0;   // |omega| > threshold
  double mean_void_ratio = 0;  // mean of the non-empty windows of the 3D void-ratio grid [-]
  double max_abs_omega_c = 0;  // [deg]
  ShearZones zones;
  int chains = 0;
  double mean_chain_length = 0;  // [grains]
  int vortices = 0, vortices_anticlockwise = 0;
};

// Runs every analysis of this module once. The 3D void ratio needs f.layer_depth > 0 (else the
// mean void ratio is left 0).
AnalysisSummary summarize(const Frame& f, const SummaryParams& p);

}  // namespace dem
