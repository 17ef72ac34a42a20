// job_schema.h: the versioned JSON job schema: defaults, units, ranges and validation.
//
// A job is {"version": 1, "scene": NAME, "params": {...}, "numerics": {...}, "output": {...}};
// anything omitted takes its default. validate_job() reports every problem with the JSON pointer
// of the offending field and the allowed range; normalize_job() returns the complete job.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace api {

struct FieldError {
  std::string pointer;   // JSON pointer of the offending field, e.g. "/params/d50"
  std::string message;   // what is wrong and what is allowed
};

// Returns the list of problems (empty when the job is valid).
std::vector<FieldError> validate_job(const nlohmann::json& job);

// An accuracy preset (numerics.preset): the settings it fills where a job leaves them out, and
// the error it was measured to have against the reference setting (docs/performance.md).
struct AccuracyPreset {
  std::string name;
  double dt_safety;      // safety factor on the stable time step [-]
  double wall_velocity;  // earth_pressure wall speed [m/s]
  double mass_scaling;   // earth_pressure inertial density scaling [-]
  nlohmann::json error;  // measured error and push time, with the command that measured it
  double damping = 0.08;        // earth_pressure Cundall local damping alpha [-] (eq. 7)
  double contact_damping = 0;   // earth_pressure normal dashpot's damping ratio zeta [-]
};
// The earth-pressure scene's grain-size presets (params.preset) by name: the params each fills
// unless the job gives them (d50, count; at d50_1mm the settling too).
const nlohmann::json& grain_size_presets();
const std::vector<AccuracyPreset>& accuracy_presets();
const AccuracyPreset& accuracy_preset(const std::string& name);  // "default" for an unknown name

// The job with every default filled in. Precondition: validate_job(job) is empty.
nlohmann::json normalize_job(const nlohmann::json& job);

// Scene templates: {"version", "scenes": [{"name", "description", "defaults": {...}, "fields",
// "presets", "accuracy_presets"}], "schema": job_json_schema()}.
nlohmann::json scenes_catalog();

// The JSON Schema (draft 2020-12) of a job, from the same table of fields as validate_job: one
// object schema per scene (oneOf, told apart by "scene"), each field with its type, range,
// choices, default, unit ("x-unit") and help. Served in the catalog and in the OpenAPI document.
nlohmann::json job_json_schema();

// The complete default job of a scene (what `dem scene NAME` prints); throws on an unknown name.
nlohmann::json default_job(const std::string& scene);

// Limits the daemon enforces on top of validation (configurable there).
struct JobLimits {
  long long max_particles = 2'000'000;
  long long max_steps = 2'000'000'000;
};
std::vector<FieldError> check_limits(const nlohmann::json& normalized_job, const JobLimits& lim);

}  // namespace api
