// frame_output.h: a run's frames: taking one (a copy of the state), its analyses, its files
// (frames/NNNNNN/*.json, frames/index.json, series.json), on the job's output thread or on the
// run's own, and their place in the result file.
//
// A frame is a copy of the state (core/frame.h), so its analyses and files need nothing of the
// engine once it is taken: the run posts it to the output thread and steps on, or writes it
// itself between chunks (RunLoop::take_frame says which).
#pragma once
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/output_thread.h"
#include "api/result_file.h"
#include "core/analysis_grid.h"
#include "core/frame.h"
#include "core/model.h"
#include "core/state.h"

namespace api {

// What a frame's analyses need of the job, copied when the frame is taken (the output thread
// then reads nothing of the run's job or scene).
struct FrameSettings {
  double d50 = 0;       // [m]
  double window = 0;    // analysis window [d50]
  double stride = 0;    // window stride [d50]
  double wall_top = 0;  // top of the wall [m]
  int curved_sense = 1;  // +1 the curved shear zone turns clockwise (passive), -1 active
  bool beside = true;  // on the output thread; else on the run's thread, on `threads` threads
  int threads = 1;
};

// The references a frame's rotations and displacements are measured from: the grains'
// rotation about z [rad] when the scene's main phase began (empty: none, rotations from 0) and
// their positions [m] at the previous frame (empty: displacements 0).
struct FrameBaseline {
  std::vector<double> rot_ref, prev_x, prev_y;
};

// Copies the state's free grains and their contacts into frame `index`, with rotations and
// displacements from `base`; the positions become base's previous positions.
dem::Frame make_frame(const dem::Model& m, const dem::State& s,
                      const std::vector<uint32_t>& free_grains, int index, double u_over_h,
                      double layer_depth, FrameBaseline& base);

// Analyses of one frame: the windowed grids and the shear zones (the body lies in
// [x0, x1] x [y0, y1]; an empty body gets none). Deterministic: the same frame always gives the
// same extras.
struct Analysis {
  FrameExtras extras;
  nlohmann::json shear = nlohmann::json::object();  // shear zones, chains and vortex counts
  nlohmann::json vortices = nlohmann::json::array();
  dem::Grid e, w;
  bool grids = false;
};
Analysis analyse_frame(const dem::Frame& f, const dem::Rect& body, const FrameSettings& fs);

// out/frames/NNNNNN
std::string frame_dir(const std::string& out, int index);

// Reads a frame back from its JSON files (for the result file, so that a resumed run writes
// exactly what an uninterrupted one does).
bool load_frame(const std::string& dir, const nlohmann::json& entry, dem::Frame* f);

class FrameOutput {
 public:
  using FrameEvent = std::function<void(const nlohmann::json&)>;
  FrameOutput(std::string out_dir, FrameEvent on_frame)
      : out_dir_(std::move(out_dir)), on_frame_(std::move(on_frame)) {}

  // Queues the frame's analyses and files on the output thread (fs.beside); `series` is the
  // series text when the frame was taken.
  void post(std::shared_ptr<dem::Frame> f, const dem::Rect& body, const FrameSettings& fs,
            std::shared_ptr<std::string> series);
  // Writes the frame here, after the frames queued before it, and sends the events.
  void write_here(dem::Frame& f, const dem::Rect& body, const FrameSettings& fs,
                  const std::string& series);
  // On the run's thread: the frame events of the frames written since the last call.
  void deliver();
  // Waits for the frames posted so far and sends their events (before the run relies on their
  // files, or on index(): the output thread alone touches the frames' records while it is busy).
  void finish();
  // Makes the frame files written without their own fsync durable: one syncfs(2) of the output
  // folder's file system instead of one fsync per file (7 per frame). Called on the output
  // thread after a frame when no other waits (its 0.01-0.2 s then pass beside the steps), and by
  // the run before it relies on the files.
  void sync();

  // The output thread analyses or renders a frame now (not while it waits for the disk).
  bool computing() const { return computing_.load(std::memory_order_relaxed); }
  double busy_s() const { return output_.busy_s(); }
  // frames/index.json: one entry per frame written (restored from a checkpoint)
  const nlohmann::json& index() const { return index_; }
  void set_index(nlohmann::json index) { index_ = std::move(index); }

  // Writes every frame of the index into the result file: a frame of this attempt from memory
  // with the extras analysed when it was taken, one of an earlier attempt (a resumed run) read
  // back from its files and analysed again (the same input, so the same result) with `fs`.
  // False with *err naming the frame that could not be read.
  bool write_to(ResultWriter& w, const FrameSettings& fs, std::string* err);

 private:
  void write(dem::Frame& f, const dem::Rect& body, const FrameSettings& fs,
             const std::string& series);

  const std::string out_dir_;
  const FrameEvent on_frame_;
  nlohmann::json index_ = nlohmann::json::array();
  std::map<int, FrameExtras> extras_;  // analyses of the frames taken in this attempt
  std::map<int, dem::Frame> frames_;   // and those frames, up to a size (write)
  std::size_t frame_cache_bytes_ = 0;
  bool unsynced_ = false;  // frame files written since the last sync()
  std::atomic<bool> computing_{false};
  std::mutex written_mu_;
  std::vector<nlohmann::json> written_;  // index entries of the frames written, events not sent
  // last: destroyed first, so that a task still queued finds the members above
  OutputThread output_{2};
};

}  // namespace api
