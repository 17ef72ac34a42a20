// job_runner.h: runs one job (JSON, the schema of job_schema.h) to completion, writing its
// results into a directory. This is the single entry point shared by the CLI (`dem run`) and the
// daemon's workers; it is thread-compatible (one call per job, any number of jobs at once).
//
// Files written under out_dir (each written to a temporary name and renamed into place, so a
// crash never leaves a half-written file where a good one was):
//   job.json                 the normalised job (every default filled in)
//   series.json              {"columns": [names], "units": [...], "rows": [[...], ...]}
//   frames/index.json        [{"frame": N, "u_over_h": ..., "step": ..., "time": ...}, ...]
//   frames/NNNNNN/rotation.json, void_ratio.json   grids: {nx, ny, origin:[x,y], spacing:[dx,dy],
//                                                  values:[row-major, ny rows of nx], units}
//   frames/NNNNNN/particles.json   {"id":[], "x":[], "y":[], "r":[], "vx":[], "vy":[],
//                                   "omega_deg":[], "dx":[], "dy":[]}
//   frames/NNNNNN/contacts.json    {"i":[], "j":[], "fn":[], "mean_fn": ..}
//   checkpoint.bin           engine state for resume (periodically; removed at success)
//   summary.json             the final summary (also returned)
//   result.h5, result.xdmf   the complete result (HDF5 layout in docs/results.md)
#pragma once
#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "api/packing_source.h"

namespace api {

struct RunOptions {
  std::string out_dir;           // created if missing
  int threads = 1;               // engine threads for this job
  bool resume = false;           // continue from out_dir/checkpoint.bin when present
  double checkpoint_interval_s = 30;  // wall-clock seconds between checkpoints (0 = never)
  const std::atomic<bool>* cancel = nullptr;  // set to true to stop within about a second
  PackingAccess packing;         // which files params.packing may name (packing_source.h)
  // The prepared-state cache (prepared_cache.h): its folder ("": none) and size limit [bytes]
  // (0: none), and the name this run's entries give as their origin (the daemon's job id; "":
  // out_dir).
  std::string prepared_dir;
  std::uint64_t prepared_max_bytes = 0;
  std::string job_id;
};

// Progress event, called from the running thread about every 0.25 s of wall time:
//   {"phase": "settle"|"push"|"run", "progress": 0..1 (the phase's), "overall": 0..1 (the
//    job's, every phase by its share), "step": N, "time_s": simulated, "u_over_h": .., "K": ..,
//    "contacts": .., "eta_s": seconds left (-1 while not known), "particle_steps_per_s": ..}
//   A job that reuses a settled packing starts with one event of the settling phase at 1 that
//   carries "settled_packing" (prepared_cache.h).
// Frame event, after each frame is written: {"frame": N, "u_over_h": .., "fields": [names]}
struct RunCallbacks {
  std::function<void(const nlohmann::json&)> on_progress;
  std::function<void(const nlohmann::json&)> on_frame;
};

struct RunResult {
  enum class Status { kSucceeded, kFailed, kCancelled } status = Status::kFailed;
  std::string error;             // non-empty when failed: what happened, and what to change
  nlohmann::json summary;        // {"steps", "particles", "wall_s", "particle_steps_per_s", ...}
};

// Runs a job that has passed validation (job_schema.h). Never throws: every failure, including
// an unstable simulation, comes back as Status::kFailed with a message.
RunResult run_job(const nlohmann::json& job, const RunOptions& options,
                  const RunCallbacks& callbacks = {});

}  // namespace api
