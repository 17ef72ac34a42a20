// run_summary.h: the entries of a run's summary that every scene has (the scene's own come from
// its driver, SceneDriver::add_summary): steps, particles, speed, threads, and where the wall
// time went.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/thread_chooser.h"

namespace api {

struct RunTotals {
  int64_t steps = 0;
  std::size_t particles = 0;
  double wall_s = 0;  // over all attempts [s]
  std::string step_variant;
  int threads = 1;
  const ThreadChooser* chooser = nullptr;  // the run chose its threads itself; else null
  double dt_s = 0;  // the last time step [s]
  bool resumed = false;
  int frames = 0;
};

// {"steps", "particles", "wall_s", "particle_steps_per_s", "step_variant", "threads",
//  "thread_choice", "omp_env", "dt_s", "resumed", "frames"}
nlohmann::json summary_json(const RunTotals& t);

struct RunTiming {
  std::vector<std::pair<std::string, double>> phases;  // each phase but the last, its time [s]
  double before_last = 0;  // their sum [s]
  std::string last_phase;  // its time is the rest of run_s
  double run_s = 0;        // the whole run, before the result file [s]
  double output_s = 0;     // what the run waited for analysis and output [s]
  double result_s = 0;     // writing the result file [s]
  double background_s = 0;  // the output thread's own time [s]
};

// Adds "timing_s" and "analysis_output_fraction" to the summary.
void add_timing(nlohmann::json& sum, const RunTiming& t);

}  // namespace api
