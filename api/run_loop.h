// run_loop.h: the generic run of one job: the scene's phases (its driver, scene_driver.h) in
// chunks of steps, and between chunks (never inside the step) the series samples, the frames,
// the stability guard, progress events, cancellation and checkpoints; at the end the summary
// and the result file.
#pragma once
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/checkpoint.h"
#include "api/frame_output.h"
#include "api/job_runner.h"
#include "api/prepared_cache.h"
#include "api/run_support.h"
#include "api/scene_driver.h"
#include "api/series.h"
#include "api/thread_chooser.h"
#include "core/simulation.h"
#include "core/stability.h"

namespace api {

class RunLoop {
 public:
  // job: normalised (job_schema.h); driver: its scene's, not built yet
  RunLoop(nlohmann::json job, const RunOptions& opt, const RunCallbacks& cb,
          std::unique_ptr<SceneDriver> driver);

  RunResult run();

  // --- for the scene drivers, inside run_phase ---
  const nlohmann::json& job() const { return job_; }
  bool cancelled() const { return opt_.cancel && opt_.cancel->load(); }
  int64_t total_steps() const { return total_steps_; }
  // n steps of m (a model of the scene) with hook, counted in the run's steps, on the thread
  // count that the chooser picks when the run chooses the threads itself, else on the job's
  void advance(dem::Model& m, int64_t n, const dem::StepHook& hook = nullptr);
  // n steps, then the stability guard: "" or its error
  std::string chunk(dem::Model& m, int64_t n);
  // the stability guard alone, and its reset (a rebuilt scene starts a new history)
  std::string check_guard(const dem::Model& m);
  void reset_guard() { guard_ = dem::GuardState{}; }
  // work [J] of sources the guard's next check should allow besides those it sees itself
  // (dem::GuardState::external_work)
  void add_source_work(double joules) { guard_.external_work += joules; }
  // The series sample and the frames due at position x (the scene's u/h or time), with
  // tolerances; then the events of the frames written. Samples follow each other `every`
  // apart from start_samples(first).
  void observe(const dem::Model& m, double x, double every, double sample_tol, double frame_tol);
  void start_samples(double first) { next_sample_ = first; }
  // the position of the next sample or frame
  double next_mark() const;
  // adds frames every `every` up to `end` to the job's frames_at
  void add_frame_marks(double every, double end);
  void record(const dem::Model& m);
  void take_frame(const dem::Model& m);
  FrameBaseline& baseline() { return baseline_; }
  // a progress event of the running phase, at most every 0.25 s
  void progress(double frac, bool force = false);
  // a checkpoint when opt.checkpoint_interval_s has passed since the last (always if force)
  void checkpoint(bool force = false);

 private:
  void choose_threads();
  // the checkpoint of now; the engine's part of it (guard) and its restore with the scene's
  Checkpoint snapshot(RunClock::time_point now) const;
  void save_engine(nlohmann::json& meta) const;
  bool restore_engine(const Checkpoint& c);
  bool restore();
  // the prepared-state cache (prepared_cache.h): start from a stored state; store this run's
  bool reuse_prepared();
  void store_prepared();
  RunResult finish(RunResult res, bool resumed);
  double elapsed() const {
    return wall_s_ + std::chrono::duration<double>(RunClock::now() - t0_).count();
  }
  double phase_time(std::size_t k) const;

  nlohmann::json job_;
  RunOptions opt_;
  RunCallbacks cb_;
  std::unique_ptr<SceneDriver> driver_;
  std::unique_ptr<Series> series_;
  std::size_t phase_ = 0;  // the phase running (phases().size(): done)
  std::vector<double> frame_marks_;  // positions of the frames still to take
  double next_sample_ = 0;
  int next_frame_ = 0;
  FrameBaseline baseline_;
  int threads_ = 1;
  bool adapt_ = false;  // the run chose threads_ (> 1) itself: chooser_ picks 1 or threads_
  ThreadChooser chooser_{1};
  dem::GuardState guard_;
  int64_t total_steps_ = 0;
  double wall_s_ = 0;  // wall time of earlier attempts [s]
  // where the wall time went, over attempts [s]: each phase but the last (the last is the rest),
  // and the analysis and output inside the run (series samples, frames with their analysis,
  // checkpoints)
  std::vector<double> phase_s_;
  double output_s_ = 0;
  double background_s_ = 0;  // the output thread's time in earlier attempts [s]
  double phase_from_ = -1;   // elapsed() when the running phase began [s]; -1: none runs
  // the ETA's reference: the phase start it was taken at, the overall fraction and elapsed()
  // [s] there
  double progress_phase_from_ = -2, overall_from_ = 0, el_from_ = 0;
  RunClock::time_point t0_ = RunClock::now(), last_progress_{}, last_ckpt_ = RunClock::now();
  PreparedKey key_;            // the preparation's key (empty id: no cache for this run)
  nlohmann::json prepared_;    // the summary's settled_packing block
  nlohmann::json progress_note_;  // fields the next progress event carries besides its own
  // last: destroyed first, so that a frame task still queued finds the members above
  FrameOutput frames_;
};

}  // namespace api
