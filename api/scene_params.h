// scene_params.h: the engine's settings from a normalised job's JSON (job_schema.h), shared by
// the scene drivers.
#pragma once
#include <nlohmann/json.hpp>

#include "core/model.h"

namespace api {

dem::Numerics numerics_from(const nlohmann::json& numerics);  // job["numerics"]
dem::Material material_from(const nlohmann::json& material);  // job["params"]["material"]

}  // namespace api
