// scene_driver.h: a scene as one unit behind the run loop (run_loop.h): its builder, its
// phases, its series columns, its frames' geometry, its summary and what it keeps in a
// checkpoint. The run loop drives any scene through this interface; adding a scene adds its
// driver's files, a row in scene_drivers.cc and its fields in job_schema.cc.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/frame_output.h"
#include "api/packing_source.h"
#include "core/analysis_grid.h"
#include "core/model.h"
#include "core/state.h"

namespace api {

class RunLoop;
struct Series;

// One phase of a scene: its name (the progress events' "phase", a key of the summary's
// timing_s) and its share of the job's overall progress [0, 1].
struct Phase {
  std::string name;
  double share = 1;
};

// A series column: name and units.
struct Column {
  std::string name, units;
};

class SceneDriver {
 public:
  virtual ~SceneDriver() = default;

  // Builds the scene's models and initial state from the normalised job; "" or the error.
  // `packing` says which files the job's given grains may come from (packing_source.h).
  virtual std::string build(const nlohmann::json& job, const PackingAccess& packing) = 0;
  // The state the engine steps, and the scene's main model (its grains are the run's particles).
  virtual dem::State& state() = 0;
  virtual const dem::Model& model() const = 0;
  // Sets the engine's thread count on every model of the scene (also on a model rebuilt later).
  virtual void set_threads(int threads) = 0;

  // The phases, in order; run_phase(k) runs phase k to its end (or returns early when the run
  // is cancelled, loop.cancelled()), resuming where a restored checkpoint left it; "" or the
  // error that stops the job.
  virtual const std::vector<Phase>& phases() const = 0;
  virtual std::string run_phase(int k, RunLoop& loop) = 0;

  // The scene's own series columns, before the run loop's common ones (series.h), and their
  // values now.
  virtual std::vector<Column> columns() const = 0;
  virtual void sample(std::vector<double>& row) const = 0;
  // The region whose contacts the series counts (contacts_region) [m].
  virtual dem::Rect contact_region() const = 0;
  // Scene fields of a progress event (progress events: job_runner.h).
  virtual void add_progress(nlohmann::json& /*event*/) const {}

  // Frames: the grains a frame holds, its position in the scene's run (u/h; 0 where the scene
  // has none), the layer depth [m], the body its analyses cover (empty: none) and their
  // settings (d50, wall top, sense of the curved zone).
  virtual const std::vector<uint32_t>& free_grains() const = 0;
  virtual double frame_position() const = 0;
  virtual double layer_depth() const = 0;
  virtual dem::Rect body(const dem::Model& m) const = 0;
  virtual FrameSettings frame_settings() const = 0;

  // The scene's entries of the summary, from the series and the frames' index.
  virtual void add_summary(nlohmann::json& /*summary*/, const Series& /*series*/,
                           const nlohmann::json& /*frame_index*/) const {}

  // What the scene keeps in a checkpoint's meta, and its restore, before the engine state is
  // read back (a scene rebuilt on restore must have the state's size); false if it cannot.
  virtual void save(nlohmann::json& /*meta*/) const {}
  virtual bool restore(const nlohmann::json& /*meta*/) { return true; }

  // Preparation (prepared_cache.h): the number of leading phases whose end state depends on
  // nothing but preparation_key(job) (0: none, the run loop then neither stores nor reuses a
  // state), and that part of the normalised job: every field the preparation phases read, and
  // whatever else may change the state's bits (the body's extent sets the neighbour grid's
  // origin, hence the order of the pairs and of their sums). Called after build().
  virtual int prepared_phases() const { return 0; }
  virtual nlohmann::json preparation_key(const nlohmann::json& /*job*/) const { return nullptr; }
};

// The driver of a scene named in a job's "scene" (job_schema.cc: scene_names()); null if none.
std::unique_ptr<SceneDriver> make_scene_driver(const std::string& scene);

}  // namespace api
