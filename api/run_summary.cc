// run_summary.cc: see run_summary.h.
#include "api/run_summary.h"

#include <cstdlib>

#include "api/run_support.h"

namespace api {
namespace {

using nlohmann::json;

// The OpenMP settings of the environment the run had (null where unset): they change the speed
// of a multi-thread run, on a busy machine above all (docs/performance.md, "On a busy machine";
// bench/spin_compare.sh).
json omp_env() {
  json e = json::object();
  for (const char* k : {"GOMP_SPINCOUNT", "OMP_WAIT_POLICY"}) {
    const char* v = std::getenv(k);
    e[k] = v ? json(v) : json(nullptr);
  }
  return e;
}

}  // namespace

json summary_json(const RunTotals& t) {
  const double el = t.wall_s;
  return {{"steps", t.steps}, {"particles", t.particles}, {"wall_s", fin(el)},
          {"particle_steps_per_s", el > 0 ? fin(t.steps * double(t.particles) / el) : 0.0},
          {"step_variant", t.step_variant}, {"threads", t.threads},
          {"thread_choice", t.chooser ? json{{"steps_on_1", t.chooser->steps_on_one()},
                                             {"steps_on_max", t.chooser->steps_on_max()},
                                             {"switches", t.chooser->switches()}}
                                      : json(nullptr)},
          {"omp_env", omp_env()},
          {"dt_s", fin(t.dt_s)}, {"resumed", t.resumed}, {"frames", t.frames}};
}

void add_timing(json& sum, const RunTiming& t) {
  const double total = t.run_s + t.result_s;
  // analysis_output: what the run waited for (series samples, taking frames, the frames
  // written between chunks, checkpoints, the last frames); the frames beside the steps took
  // the output thread analysis_output_background of its own time
  json tm = {{"analysis_output", fin(t.output_s)}, {"result_file", fin(t.result_s)},
             {"analysis_output_background", fin(t.background_s)}, {"total", fin(total)}};
  for (const auto& [name, s] : t.phases) tm[name] = fin(s);
  tm[t.last_phase] = fin(t.run_s - t.before_last);
  sum["timing_s"] = tm;
  // the share of the run spent waiting for analysis and output rather than stepping (the
  // output thread's own time, beside the steps, is not in it: analysis_output_background)
  sum["analysis_output_fraction"] = total > 0 ? fin((t.output_s + t.result_s) / total) : 0.0;
}

}  // namespace api
