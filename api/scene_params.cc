// scene_params.cc: see scene_params.h.
#include "api/scene_params.h"

namespace api {

dem::Numerics numerics_from(const nlohmann::json& n) {
  dem::Numerics num;
  num.dt = n["dt"].get<double>();
  num.dt_safety = n["dt_safety"].get<double>();
  num.damping = n["damping"].get<double>();
  num.contact_damping = n["contact_damping"].get<double>();
  num.skin = n["skin"].get<double>();
  num.mass_scaling = n["mass_scaling"].get<double>();
  num.rolling = n["rolling"].get<bool>();
  num.twisting = n["twisting"].get<bool>();
  num.rolling_limit_radius = n["rolling_limit_radius"] == "min" ? dem::RollingLimitRadius::kMin
                                                                : dem::RollingLimitRadius::kMean;
  const std::string law = n["rolling_law"].get<std::string>();
  num.rolling_law = law == "elastic" ? dem::RollingLaw::kElastic
                  : law == "total"   ? dem::RollingLaw::kTotal
                                     : dem::RollingLaw::kIncremental;
  num.max_overlap_ratio = n["max_overlap_ratio"].get<double>();
  // no output of a job reads the 3D grains' orientations (frames carry the rotation about z,
  // State::rot_z; a checkpoint restores the orientations as they were, the identity): the step
  // skips them
  num.orientations = false;
  return num;
}

dem::Material material_from(const nlohmann::json& m) {
  dem::Material mat;
  mat.E_c = m["E_c"].get<double>();
  mat.nu_c = m["nu_c"].get<double>();
  mat.friction_deg = m["friction_deg"].get<double>();
  mat.beta = m["beta"].get<double>();
  mat.eta = m["eta"].get<double>();
  mat.density = m["density"].get<double>();
  return mat;
}

}  // namespace api
