// analysis_chains.h: per-grain stresses and force chains (paper, section 3, Figs. 7 and 9:
// "force chains of heavily loaded grain contacts"; red = normal force above the mean).
//
// Grain stress (Love-Weber average over one grain, e.g. Christoffersen et al. 1981, J. Appl.
// Mech. 48; as used by Peters et al. 2005):
//   sigma_i = -(1/V_i) sum_c f_c (x) l_c,
// f_c the force on grain i at contact c, l_c the branch vector from the centre of i to the contact
// point (on the line of centres, at r_i - delta/2 from the centre, delta = overlap). The minus
// sign makes compression positive (soil-mechanics convention). The tensor is symmetrised (the
// rolling moments of the contact law make the raw average slightly asymmetric). V_i is the sphere
// volume 4/3 pi r^3 (or the disc area pi r^2 when `per_area` is set).
//
// Force chains (Peters, Muthuswamy, Wibowo, Tordesillas 2005, "Characterization of force chains
// in granular material", Phys. Rev. E 72, 041307): a chain is a sequence of >= 3 grains, each
// "highly stressed" (major principal stress sigma_1 above the mean sigma_1 of all grains), each in
// contact with the next, where the branch vector to the next grain lies within alpha (45 deg) of
// the major principal directions of both grains. Implementation: every highly stressed grain i
// picks, in each sense +p_i and -p_i of its major direction, the contacting highly stressed grain
// j whose branch vector is best aligned with that sense, subject to angle(b, +-p_i) < alpha and
// angle(b, p_j axis) < alpha. A link i-j is kept when the choice is mutual (j also picked i).
// Every grain then has at most two links, so the links form disjoint paths (and rare cycles);
// each with >= min_grains grains is a chain, listed in order along the path. The mutual choice is
// a documented variant of Peters' marching algorithm that makes the result independent of the
// order of the grains and gives every grain to at most one chain.
#pragma once
#include <cstdint>
#include <vector>

#include "core/frame.h"

namespace dem {

struct GrainStress {
  double sxx = 0, syy = 0, sxy = 0;  // symmetrised stress, compression positive [Pa]
  double s1 = 0, s2 = 0;             // major and minor principal stress, s1 >= s2 [Pa]
  double angle_deg = 0;              // direction of s1 to the x axis, in (-90, 90] [deg]
  int contacts = 0;                  // grain-grain contacts in force
};

// Per-grain stresses from the frame's contacts (length n).
std::vector<GrainStress> grain_stresses(const Frame& f, bool per_area = false);

struct ChainParams {
  double alpha_deg = 45;  // alignment tolerance (Peters et al. 2005) [deg]
  int min_grains = 3;     // shortest chain [grains]
};

struct ForceChains {
  std::vector<std::vector<uint32_t>> chains;  // grain indices, in order along each chain
  std::vector<int> chain_of;                  // n: index into `chains`, or -1
  std::vector<uint8_t> highly_stressed;       // n: s1 > mean s1
  double mean_s1 = 0;                         // mean major principal stress of all grains [Pa]
  int count = 0;                              // chains.size()
  double mean_length = 0;                     // mean grains per chain (0 if none)
  int grains_in_chains = 0;
};

ForceChains find_force_chains(const Frame& f, const std::vector<GrainStress>& stress,
                              const ChainParams& p = {});
ForceChains find_force_chains(const Frame& f, const ChainParams& p = {});

// Contacts carrying more than the mean normal force (the paper's red contacts, Fig. 7).
struct StrongContacts {
  double mean_fn = 0;            // mean normal force over all nc contacts [N]
  std::vector<uint8_t> strong;   // nc: fn > mean_fn
  int count = 0;
};
StrongContacts strong_contacts(const Frame& f);

}  // namespace dem
