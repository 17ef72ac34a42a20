// job_runner.cc: JSON job -> scene -> engine loop -> analyses -> result files.
//
// The engine loop runs in chunks of numerics.guard_interval steps; between chunks (never inside
// the hot loop) the runner samples the series, takes frames, runs the stability guard, reports
// progress, checks for cancellation and writes checkpoints.
#include "api/job_runner.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "api/job_schema.h"
#include "api/json_arrays.h"
#include "api/output_thread.h"
#include "api/side_by_side.h"
#include "api/thread_chooser.h"
#include "api/packing_io.h"
#include "api/result_file.h"
#include "core/analysis_chains.h"
#include "core/analysis_grid.h"
#include "core/analysis_shear.h"
#include "core/analysis_vortex.h"
#include "core/frame.h"
#include "core/generate.h"
#include "core/neighbor_list.h"
#include "core/scene_earth_pressure.h"
#include "core/simulation.h"
#include "core/stability.h"
#include "core/state_io.h"

namespace api {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// Adds the wall time of its scope to `acc` [s] (the runner's accounting of analysis and output).
struct ScopedTimer {
  explicit ScopedTimer(double& acc) : acc_(acc) {}
  ~ScopedTimer() { acc_ += std::chrono::duration<double>(Clock::now() - t0_).count(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;
  double& acc_;
  Clock::time_point t0_ = Clock::now();
};

// A frame's files could not be written (the output thread's tasks throw it; the job fails with
// its message).
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What a frame's analyses need of the job, copied when the frame is taken (the output thread
// then reads nothing of the runner's job or scene).
struct FrameSettings {
  double d50 = 0, window = 0, stride = 0, wall_top = 0;  // [m], [d50], [d50], [m]
  int curved_sense = 1;
  bool beside = true;  // on the output thread; else on the run's thread, on `threads` threads
  int threads = 1;
};

bool make_dirs(const std::string& path) {
  std::string cur;
  std::stringstream ss(path);
  std::string part;
  if (!path.empty() && path[0] == '/') cur = "/";
  while (std::getline(ss, part, '/')) {
    if (part.empty()) continue;
    cur += part + "/";
    if (mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) return false;
  }
  return true;
}

// Writes a file atomically: to NAME.tmp, flushed (and synced unless `sync` is false: the caller
// then syncs the file system before it relies on the file, Runner::sync_outputs), then renamed
// over NAME.
bool write_atomic(const std::string& path, const std::string& data, bool sync = true) {
  const std::string tmp = path + ".tmp";
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return false;
  bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  ok = std::fflush(f) == 0 && ok;
  if (sync) ok = fsync(fileno(f)) == 0 && ok;
  ok = std::fclose(f) == 0 && ok;
  return ok && std::rename(tmp.c_str(), path.c_str()) == 0;
}

bool read_file(const std::string& path, std::string* out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  *out = ss.str();
  return true;
}

// JSON numbers must be finite: a non-finite value never reaches a file or a response.
double fin(double v) { return std::isfinite(v) ? v : 0.0; }

dem::Numerics numerics_from(const json& n) {
  dem::Numerics num;
  num.dt = n["dt"].get<double>();
  num.dt_safety = n["dt_safety"].get<double>();
  num.damping = n["damping"].get<double>();
  num.skin = n["skin"].get<double>();
  num.mass_scaling = n["mass_scaling"].get<double>();
  num.rolling = n["rolling"].get<bool>();
  num.twisting = n["twisting"].get<bool>();
  num.rolling_limit_radius = n["rolling_limit_radius"] == "min" ? dem::RollingLimitRadius::kMin
                                                                : dem::RollingLimitRadius::kMean;
  num.max_overlap_ratio = n["max_overlap_ratio"].get<double>();
  return num;
}

dem::Material material_from(const json& m) {
  dem::Material mat;
  mat.E_c = m["E_c"].get<double>();
  mat.nu_c = m["nu_c"].get<double>();
  mat.friction_deg = m["friction_deg"].get<double>();
  mat.beta = m["beta"].get<double>();
  mat.eta = m["eta"].get<double>();
  mat.density = m["density"].get<double>();
  return mat;
}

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

// The series recorded during a run, column-major.
struct Series {
  std::vector<std::string> names = {"u_over_h", "K", "wall_force_x", "wall_force_y", "contacts",
                                    "contacts_region", "kinetic_energy", "unbalanced", "dt",
                                    "step", "time", "wall_time"};
  std::vector<std::string> units = {"-", "-", "N", "N", "-", "-", "J", "-", "s", "-", "s", "s"};
  std::vector<std::vector<double>> cols = std::vector<std::vector<double>>(12);
  void add(const std::vector<double>& row) {
    for (std::size_t k = 0; k < cols.size(); ++k) cols[k].push_back(fin(row[k]));
  }
  // series.json, {"columns", "rows", "units"}: written at every frame, so each row is rendered
  // once (api::JsonTable); a whole nlohmann dump per frame made the output of the fast preset
  // cost more than 5% of its run
  std::string to_text() { return table.text(cols); }
  api::JsonTable table{names, units};
};

class Runner {
 public:
  Runner(const json& job, const RunOptions& opt, const RunCallbacks& cb)
      : job_(normalize_job(job)), opt_(opt), cb_(cb) {}

  RunResult run();

 private:
  std::string setup();
  std::string settle();
  std::string push();
  std::string rebuild_trimmed();
  std::string run_box();
  std::string chunk(dem::Model& m, int64_t steps);
  // n steps of m (a model of S_), with hook, on the thread count that the chooser picks when
  // the runner chooses the threads itself (adapt_), else on threads_
  void advance(dem::Model& m, int64_t n, const dem::StepHook& hook = nullptr);
  void record(const dem::Model& m);
  // Takes a frame (a copy of the state): its analyses and files go to output_, or are written
  // here where all cores step much faster than one (the rule in take_frame).
  std::string take_frame(const dem::Model& m);
  // On output_ (fs.beside), or on the run's thread where the steps use all cores: a frame's
  // analyses and files, frames/index.json and series.json (`series`, the series text when the
  // frame was taken), and the frame's extras for the result file.
  void write_frame(dem::Frame& f, const dem::Rect& body, const FrameSettings& fs,
                   const std::string& series);
  // On the run's thread: the frame events of the frames written since the last call.
  void deliver_frames();
  // Waits for the frames posted so far and sends their events (before the run relies on their
  // files, or on frame_index_, extras_, frames_: output_ alone touches those while it is busy).
  void finish_output();
  void progress(const std::string& phase, double frac, bool force = false);
  bool cancelled() const { return opt_.cancel && opt_.cancel->load(); }
  void checkpoint(bool force = false);
  // Makes the frame files written without their own fsync durable: one syncfs(2) of the output
  // folder's file system instead of one fsync per file (7 per frame). Called on the output thread
  // after a frame when no other waits (its 0.01-0.2 s then pass beside the steps), and by the run
  // before it relies on the files.
  void sync_outputs() {
    if (!unsynced_) return;
    const int fd = ::open(opt_.out_dir.c_str(), O_RDONLY | O_DIRECTORY);
    if (fd >= 0) {
      if (::syncfs(fd) != 0) ::sync();
      ::close(fd);
    } else {
      ::sync();
    }
    unsynced_ = false;
  }
  bool restore();
  dem::Frame make_frame(const dem::Model& m);
  dem::Rect body_rect(const dem::Model& m) const;
  double K() const;
  // Wall speed factor [-] at wall displacement u/h: the wall starts from rest and speeds up as at
  // constant acceleration, v/v_wall = sqrt(u / u_ramp), over u/h = params.wall_ramp (started at
  // 5% so that it moves at all); a sudden start sends a stress wave that shows as a spike of K.
  // A function of the displacement, not of time, so a resumed run follows the same profile.
  double ramp(double u) const {
    if (!(wall_ramp_ > 0) || u >= wall_ramp_) return 1.0;
    return std::max(0.05, std::sqrt(u / wall_ramp_));
  }
  // +1 passive (the wall moves into the body; the curved zone turns clockwise, analysis_shear.h),
  // -1 active
  int mode_sign() const {
    return job_["params"].value("mode", std::string("passive")) == "active" ? -1 : +1;
  }
  // wall time over all attempts of the job [s]
  double elapsed() const { return wall_s_ + std::chrono::duration<double>(Clock::now() - t0_).count(); }
  double u_over_h() const {
    return std::abs(S_.state.wall_dx[S_.wall]) / S_.h;
  }

  json job_;
  RunOptions opt_;
  RunCallbacks cb_;
  std::string scene_;
  dem::EarthPressureScene S_;  // box_settle reuses its models and state fields
  bool box_ = false;
  double box_duration_ = 0;
  int phase_ = 0;              // 0 settle, 1 push, 2 done
  double gamma_ = 16750;
  Series series_;
  std::vector<double> frame_marks_;   // u/h (or time) of the frames still to take
  int next_frame_ = 0;
  json frame_index_ = json::array();
  std::map<int, FrameExtras> extras_;  // analyses of the frames taken in this attempt
  std::map<int, dem::Frame> frames_;   // and those frames, up to a size (take_frame)
  std::size_t frame_cache_bytes_ = 0;
  bool unsynced_ = false;  // frame files written since the last sync_outputs()
  double next_sample_ = 0;
  std::vector<double> rot_ref_, fx_prev_, fy_prev_;  // rotation at push start; positions at last frame
  json settle_info_ = json::object();
  dem::EarthPressureParams ep_;       // the scene's parameters (rebuilt when trimming)
  bool trimmed_ = false;
  int settle_stage_ = 0;              // 0 deposition under increased gravity, 1 at 1 g
  int64_t removed_ = 0;
  int threads_ = 1;
  bool adapt_ = false;  // the runner chose threads_ (> 1) itself: chooser_ picks 1 or threads_
  ThreadChooser chooser_{1};
  double wall_ramp_ = 0;  // params.wall_ramp [-], read at the start of push()
  std::vector<double> trim_x_, trim_y_, trim_z_, trim_r_;  // grains kept by the trim [m]
  dem::GuardState guard_;
  int64_t total_steps_ = 0;
  double wall_s_ = 0;                 // accumulated wall time over attempts [s]
  // where the wall time went, over attempts [s]: the settling phase (all of it), and the
  // analysis and output inside the run (series samples, frames with their analysis, checkpoints)
  double settle_s_ = 0, output_s_ = 0;
  double background_s_ = 0;  // the output thread's time in earlier attempts [s]
  double settle_from_ = 0;  // elapsed() when this attempt's settling began [s]
  Clock::time_point t0_ = Clock::now(), last_progress_{}, last_ckpt_ = Clock::now();
  double region_[4] = {0, 0, 0, 0};  // x0, x1, y0, y1 of the contact-count region [m]
  std::atomic<bool> output_computing_{false};  // the output thread analyses or renders a frame
  std::mutex written_mu_;
  std::vector<json> written_;  // index entries of the frames written, their events not yet sent
  // last: destroyed first, so that a task still queued finds the members above
  OutputThread output_{2};
};

double Runner::K() const {
  // K = 2 E_h / (gamma h^2 d50): E_h the horizontal force on the wall of a layer d50 deep
  return 2.0 * std::abs(S_.state.wall_fx[S_.wall]) / (gamma_ * S_.h * S_.h * S_.layer_depth);
}

void Runner::progress(const std::string& phase, double frac, bool force) {
  const auto now = Clock::now();
  if (!force && now - last_progress_ < std::chrono::milliseconds(250)) return;
  last_progress_ = now;
  if (!cb_.on_progress) return;
  const double el = wall_s_ + std::chrono::duration<double>(now - t0_).count();
  json p = {{"phase", phase}, {"progress", fin(std::min(1.0, std::max(0.0, frac)))},
            {"step", total_steps_}, {"time_s", fin(S_.state.time)},
            {"contacts", S_.state.contacts}, {"elapsed_s", fin(el)}};
  if (!box_) { p["u_over_h"] = fin(u_over_h()); p["K"] = fin(K()); }
  // ETA from the overall fraction (settling counts as the first 20%)
  const double overall = box_ ? frac : (phase == "settle" ? 0.2 * frac : 0.2 + 0.8 * frac);
  p["overall"] = fin(overall);
  p["eta_s"] = overall > 1e-3 ? fin(el * (1 - overall) / overall) : 0.0;
  p["particle_steps_per_s"] = el > 0 ? fin(total_steps_ * double(S_.push.size()) / el) : 0.0;
  cb_.on_progress(p);
}

void Runner::advance(dem::Model& m, int64_t n, const dem::StepHook& hook) {
  int t = adapt_ ? chooser_.next() : threads_;
  // while a frame's analyses and texts run, the runner's own choice of threads leaves them a core
  // (not while the output thread only waits for the disk, in its syncfs; a team
  // that shares its cores with another thread waits at every step: thread_chooser.h); the
  // chooser is not told of these runs. The step is bitwise the same on any count.
  const bool yield_core = adapt_ && t > 1 && output_computing_.load(std::memory_order_relaxed);
  if (yield_core) --t;
  m.numerics.threads = t;
  const auto t0 = Clock::now();
  dem::steps(m, S_.state, n, hook);
  if (adapt_ && !yield_core) chooser_.report(t, n, std::chrono::duration<double>(Clock::now() - t0).count());
}

std::string Runner::chunk(dem::Model& m, int64_t steps) {
  advance(m, steps);
  total_steps_ += steps;
  return dem::check_stability(m, S_.state, guard_);
}

dem::Frame Runner::make_frame(const dem::Model& m) {
  const dem::State& s = S_.state;
  dem::Frame f;
  f.index = next_frame_;
  f.step = s.step;
  f.time = s.time;
  f.u_over_h = box_ ? 0 : u_over_h();
  f.layer_depth = S_.layer_depth;
  std::vector<int32_t> pos(m.size(), -1);
  for (std::size_t k = 0; k < S_.free_grains.size(); ++k) {
    const uint32_t i = S_.free_grains[k];
    pos[i] = static_cast<int32_t>(k);
    f.id.push_back(i);
    f.x.push_back(s.x[i]); f.y.push_back(s.y[i]); f.r.push_back(m.radius[i]);
    f.vx.push_back(s.vx[i]); f.vy.push_back(s.vy[i]);
    // paper: positive = clockwise, i.e. negative rotation about +z (x right, y up)
    const double ref = rot_ref_.empty() ? 0.0 : rot_ref_[i];
    f.omega_deg.push_back(dem::paper_rotation_deg(s.rot_z[i] - ref));
    f.dx.push_back(fx_prev_.empty() ? 0.0 : s.x[i] - fx_prev_[i]);
    f.dy.push_back(fy_prev_.empty() ? 0.0 : s.y[i] - fy_prev_[i]);
  }
  const dem::PairList& P = s.pairs;
  for (std::size_t k = 0; k < P.size(); ++k) {
    if (P.fn[k] <= 0) continue;
    const int32_t a = pos[P.i[k]], b = pos[P.j[k]];
    if (a < 0 || b < 0) continue;
    f.ci.push_back(a); f.cj.push_back(b);
    f.fn.push_back(P.fn[k]); f.fx.push_back(P.f_x[k]); f.fy.push_back(P.f_y[k]);
  }
  fx_prev_ = s.x;
  fy_prev_ = s.y;
  return f;
}

json grid_json(const dem::Grid& g, const char* units) {
  json v = json::array();
  for (double x : g.values) v.push_back(fin(x));
  return {{"nx", g.nx}, {"ny", g.ny}, {"origin", {g.origin_x, g.origin_y}},
          {"spacing", {g.spacing_x, g.spacing_y}}, {"window", g.window_x}, {"values", v},
          {"counts", g.counts}, {"units", units}};
}

GridField grid_field(const dem::Grid& g, const char* name, const char* units) {
  GridField f;
  f.name = name; f.units = units; f.nx = g.nx; f.ny = g.ny;
  f.origin[0] = g.origin_x;  // node-centred: values sit at the window centres
  f.origin[1] = g.origin_y;
  f.spacing[0] = g.spacing_x; f.spacing[1] = g.spacing_y;
  f.values = g.values;
  for (double& v : f.values) v = fin(v);
  return f;
}

// Analyses of one frame: the windowed grids and the shear zones (the earth-pressure body lies
// in [x0, x1] x [y0, y1]). Deterministic: the same frame always gives the same extras.
struct Analysis {
  FrameExtras extras;
  json shear = json::object();  // shear zones, chains and vortex counts (also in frames/index.json)
  json vortices = json::array();
  dem::Grid e, w;
  bool grids = false;
};

Analysis analyse_frame(const dem::Frame& f, const dem::Rect& body, double d50, double window,
                       double stride, double wall_top, int curved_sense, int threads) {
  Analysis a;
  dem::WindowSpec spec{body, window * d50, stride * d50};
  if (f.size() == 0 || !(body.x1 - body.x0 > spec.size) || !(body.y1 - body.y0 > spec.size)) return a;
  dem::ShearZoneParams sp;
  sp.wall_x = body.x0;
  sp.bottom_y = body.y0;
  sp.wall_top_y = wall_top;
  sp.curved_sense = curved_sense;  // passive: the wedge rises, its zone turns clockwise
  dem::VortexParams vp;
  vp.bounds = body;
  vp.d50 = d50;
  dem::ShearZones z;
  dem::ForceChains chains;
  dem::VortexField vf;
  // the analyses are independent of each other: on the job's threads (the engine's, idle while
  // a frame is taken) they run side by side, each as it would alone, so the result is the same
  side_by_side(threads, {[&] { a.e = dem::void_ratio_grid(f, spec); },
                         [&] {
                           a.w = dem::rotation_grid(f, spec);
                           z = dem::find_shear_zones(a.w, sp);
                         },
                         [&] {
                           // force chains (Peters et al. 2005) and contacts above the mean
                           // normal force
                           chains = dem::find_force_chains(f);
                           a.extras.contact_strong = dem::strong_contacts(f).strong;
                           // vortices in the displacement fluctuations since the previous
                           // frame (Graftieaux et al. 2001)
                           if (f.index > 0) vf = dem::find_vortices(f, vp);
                         }});
  a.grids = true;
  a.extras.grids.push_back(grid_field(a.w, "rotation", "deg"));
  a.extras.grids.push_back(grid_field(a.e, "void_ratio", "-"));
  a.shear = {{"curved", {{"found", z.curved.found},
                         {"inclination_deg", fin(z.curved.fit_inclination_deg)},
                         {"chord_inclination_deg", fin(z.curved.chord_inclination_deg)},
                         {"thickness_m", fin(z.curved.thickness)},
                         {"thickness_d50", fin(z.curved.thickness / d50)},
                         {"thickness_fwhm_d50", fin(z.curved.thickness_fwhm / d50)},
                         {"profile_peak_deg", fin(z.curved.profile_peak)},
                         {"score_deg", fin(z.curved.score)}}},
             {"radial", {{"found", z.radial.found},
                         {"inclination_to_vertical_deg", fin(z.radial.inclination_to_vertical_deg)}}},
             {"grains_in_shear", dem::count_in_shear(f, 5.0)}};
  a.extras.shear_json = a.shear.dump();
  a.extras.chain_id.assign(chains.chain_of.begin(), chains.chain_of.end());
  json vort = json::array();
  int anticlockwise = 0;
  for (const dem::Vortex& v : vf.vortices) {
    vort.push_back({{"x", fin(v.x)}, {"y", fin(v.y)}, {"diameter", fin(v.diameter)},
                    {"sense", v.sense > 0 ? "anticlockwise" : "clockwise"},
                    {"circulation", fin(v.circulation)}});
    anticlockwise += v.sense > 0;
  }
  a.extras.vortices_json = vort.dump();
  a.shear["force_chains"] = {{"count", chains.count}, {"mean_length", fin(chains.mean_length)},
                             {"grains_in_chains", chains.grains_in_chains}};
  a.shear["vortices"] = {{"count", vort.size()}, {"anticlockwise", anticlockwise}};
  a.vortices = vort;
  return a;
}

std::string frame_dir(const std::string& out, int index) {
  char b[16];
  std::snprintf(b, sizeof b, "%06d", index);
  return out + "/frames/" + b;
}

// Reads a frame back from its JSON files (for the final HDF5 file, so that a resumed run writes
// exactly what an uninterrupted one does).
bool load_frame(const std::string& dir, const json& entry, dem::Frame* f) {
  std::string pt, ct;
  if (!read_file(dir + "/particles.json", &pt) || !read_file(dir + "/contacts.json", &ct)) return false;
  const json p = json::parse(pt, nullptr, false), c = json::parse(ct, nullptr, false);
  if (p.is_discarded() || c.is_discarded()) return false;
  f->index = entry["frame"]; f->step = entry["step"]; f->time = entry["time"];
  f->u_over_h = entry["u_over_h"]; f->layer_depth = entry.value("layer_depth", 0.0);
  p["id"].get_to(f->id); p["x"].get_to(f->x); p["y"].get_to(f->y); p["r"].get_to(f->r);
  p["vx"].get_to(f->vx); p["vy"].get_to(f->vy); p["omega_deg"].get_to(f->omega_deg);
  p["dx"].get_to(f->dx); p["dy"].get_to(f->dy);
  c["i"].get_to(f->ci); c["j"].get_to(f->cj); c["fn"].get_to(f->fn);
  c["fx"].get_to(f->fx); c["fy"].get_to(f->fy);
  return true;
}

dem::Rect Runner::body_rect(const dem::Model& m) const {
  if (box_) return dem::Rect{0, 0, 0, 0};
  const double top = dem::measure_body(S_, m, S_.state).top;
  return dem::Rect{S_.x_inner + S_.state.wall_dx[S_.wall], S_.y_inner,
                   S_.push.walls[S_.far].point[0], top};
}

std::string Runner::take_frame(const dem::Model& m) {
  ScopedTimer timer(output_s_);  // the run's wait for its output: the copy, and a full queue
  auto f = std::make_shared<dem::Frame>(make_frame(m));
  const dem::Rect body = body_rect(m);
  ++next_frame_;
  // the series so far, rendered here (JsonTable renders each row once, on this thread)
  auto series = std::make_shared<std::string>(series_.to_text());
  FrameSettings fs;
  fs.d50 = S_.d50;
  fs.window = job_["output"]["window"].get<double>();
  fs.stride = job_["output"]["stride"].get<double>();
  fs.wall_top = S_.h;
  fs.curved_sense = mode_sign();
  // Where the steps run on one thread, or on all cores but not much faster than on one, the
  // analyses and files go to the output thread, in the order the frames were taken, and the run
  // steps on meanwhile (output_thread.h). Where all cores step much faster, a frame is analysed
  // and written here on the job's threads: a core given to the output thread costs the steps
  // more than the frame holds them up (docs/performance.md: beside the steps, the output of the
  // fast job at d50 = 5 mm, two threads 1.0-1.35 times one, fell from 4.5-6.0% of the run to
  // 2.3-2.8%; the fast job at d50 = 2 mm, two threads 1.9 times one, took 3% longer).
  constexpr double kBesideBelowGain = 1.5;
  const int t = adapt_ ? chooser_.next() : threads_;
  const double gain = adapt_ ? chooser_.gain() : 0.0;
  fs.beside = t <= 1 || (gain > 0 && gain < kBesideBelowGain);
  if (fs.beside) {
    output_.post([this, f, body, fs, series] { write_frame(*f, body, fs, *series); });
    return "";
  }
  fs.threads = t;
  output_.drain();  // the frames before it first
  write_frame(*f, body, fs, *series);
  deliver_frames();
  return "";
}

void Runner::write_frame(dem::Frame& f, const dem::Rect& body, const FrameSettings& fs,
                         const std::string& series) {
  output_computing_ = fs.beside;  // cleared before the sync, and by an exception
  struct Done {
    std::atomic<bool>& flag;
    ~Done() { flag = false; }
  } done{output_computing_};
  json fields = json::array({"particles", "contacts"});
  const std::string dir = frame_dir(opt_.out_dir, f.index);
  // a frame that cannot be written fails the job (at the runner's next post or drain), rather
  // than leaving a hole in its output
  auto write_atomic = [](const std::string& path, const std::string& data, bool sync) {
    if (!api::write_atomic(path, data, sync))
      throw OutputError("cannot write " + path + ": " + std::strerror(errno));
  };
  if (!make_dirs(dir)) throw OutputError("cannot create " + dir + ": " + std::strerror(errno));
  // beside the steps on one thread, else on the job's threads (the same result on any count)
  Analysis a = analyse_frame(f, body, fs.d50, fs.window, fs.stride, fs.wall_top, fs.curved_sense,
                             fs.threads);
  if (a.grids) {
    write_atomic(dir + "/void_ratio.json", grid_json(a.e, "-").dump(), false);
    write_atomic(dir + "/rotation.json", grid_json(a.w, "deg").dump(), false);
    fields.push_back("void_ratio");
    fields.push_back("rotation");
    write_atomic(dir + "/vortices.json", a.vortices.dump(), false);
    fields.push_back("vortices");
  }
  // the two large files written straight as text (JsonArrays: the same JSON as an nlohmann
  // dump)
  double mean = 0;
  for (double v : f.fn) mean += v;
  mean = f.fn.empty() ? 0 : mean / f.fn.size();
  JsonArrays pj, cj;
  side_by_side(fs.threads, {[&] {
                              pj.add("id", f.id).add("x", f.x).add("y", f.y).add("r", f.r);
                              pj.add("vx", f.vx).add("vy", f.vy).add("omega_deg", f.omega_deg);
                              pj.add("dx", f.dx).add("dy", f.dy);
                            },
                            [&] {
                              cj.add("i", f.ci).add("j", f.cj).add("fn", f.fn).add("fx", f.fx);
                              cj.add("fy", f.fy).add("mean_fn", mean);
                              cj.add("strong", a.extras.contact_strong);
                              cj.add("chain_id", a.extras.chain_id);
                            }});
  write_atomic(dir + "/particles.json", pj.str(), false);
  write_atomic(dir + "/contacts.json", cj.str(), false);
  json entry = {{"frame", f.index}, {"u_over_h", fin(f.u_over_h)}, {"step", f.step},
                {"time", fin(f.time)}, {"layer_depth", f.layer_depth}, {"fields", fields},
                {"shear", a.shear}, {"body", {body.x0, body.y0, body.x1, body.y1}}};
  // frames/index.json lists a frame once its files are written
  frame_index_.push_back(entry);
  write_atomic(opt_.out_dir + "/frames/index.json", frame_index_.dump(), false);
  write_atomic(opt_.out_dir + "/series.json", series, false);
  unsynced_ = true;
  output_computing_ = false;  // the sync only waits for the disk
  // beside the steps, synced here (a checkpoint may list the frame once it is written) unless
  // another frame waits, whose sync covers this one's files too (syncfs): a burst of frames does
  // not wait on one sync each. On the run's thread the sync waits for a checkpoint or the
  // summary, one syncfs for them all.
  if (fs.beside && output_.queued() == 0) sync_outputs();
  extras_[f.index] = a.extras;  // for the result file, which would otherwise analyse it again
  // and the frame itself while the kept frames stay small (the result file then need not read
  // its JSON files back); beyond kFrameCacheBytes the result file reads them
  constexpr std::size_t kFrameCacheBytes = 64u << 20;
  const std::size_t bytes = 8 * (10 * f.size() + 5 * f.fn.size());
  if (frame_cache_bytes_ + bytes <= kFrameCacheBytes) {
    frame_cache_bytes_ += bytes;
    frames_[f.index] = std::move(f);
  }
  // the frame event goes out from the run's own thread (deliver_frames)
  std::lock_guard<std::mutex> lock(written_mu_);
  written_.push_back(std::move(entry));
}

void Runner::deliver_frames() {
  std::vector<json> ready;
  {
    std::lock_guard<std::mutex> lock(written_mu_);
    ready.swap(written_);
  }
  if (cb_.on_frame)
    for (const json& e : ready) cb_.on_frame(e);
}

void Runner::finish_output() {
  output_.drain();
  deliver_frames();
}

void Runner::record(const dem::Model& m) {
  ScopedTimer timer(output_s_);
  const dem::State& s = S_.state;
  // contacts in the region: a fixed window in the middle of the body
  int64_t region = 0;
  const dem::PairList& P = s.pairs;
  const double x0 = region_[0], x1 = region_[1], y0 = region_[2], y1 = region_[3];
  const double* sx = s.x.data();
  const double* sy = s.y.data();
  const double* fn = P.fn.data();
  const uint32_t* pi = P.i.data();
#pragma omp simd reduction(+ : region)
  for (std::size_t k = 0; k < P.size(); ++k) {  // without branches: this runs at every sample
    const double x = sx[pi[k]], y = sy[pi[k]];
    region += (fn[k] > 0) & (x >= x0) & (x < x1) & (y >= y0) & (y < y1);
  }
  const double el = wall_s_ + std::chrono::duration<double>(Clock::now() - t0_).count();
  series_.add({box_ ? 0 : u_over_h(), box_ ? 0 : K(), s.wall_fx[S_.wall], s.wall_fy[S_.wall],
               double(s.contacts), double(region), dem::kinetic_energy(m, s),
               dem::unbalanced_force(m, s), s.dt, double(s.step), s.time, el});
}

std::string Runner::setup() {
  scene_ = job_["scene"].get<std::string>();
  const json& p = job_["params"];
  const json& n = job_["numerics"];
  box_ = scene_ == "box_settle";
  for (double v : job_["output"]["frames_at"]) frame_marks_.push_back(v);
  if (box_) {
    dem::Model m;
    m.material = material_from(p["material"]);
    m.numerics = numerics_from(n);
    const bool planar = p["planar"].get<bool>();
    const double bx = p["box"][0], by = p["box"][1], bz = p["box"][2];
    dem::GenerateParams gp;
    gp.count = p["count"].get<std::size_t>();
    gp.r_lo = p["r_min"]; gp.r_hi = p["r_max"];
    gp.lo[0] = 0; gp.hi[0] = bx; gp.lo[1] = 0; gp.hi[1] = by;
    gp.lo[2] = planar ? -gp.r_hi : 0; gp.hi[2] = planar ? gp.r_hi : bz;
    gp.planar = planar;
    gp.seed = p["seed"].get<uint64_t>();
    dem::Generated g = dem::generate_grains(gp);
    if (!g.error.empty()) return g.error;
    for (double r : g.r) dem::add_sphere(m, r, planar ? dem::kDofPlanar : 0);
    auto wall = [&](double px, double py, double pz, double nx, double ny, double nz, const char* name) {
      dem::Wall w; w.name = name;
      w.point[0] = px; w.point[1] = py; w.point[2] = pz;
      w.normal[0] = nx; w.normal[1] = ny; w.normal[2] = nz;
      w.friction_deg = m.material.friction_deg;
      m.walls.push_back(w);
    };
    wall(0, 0, 0, 0, 1, 0, "bottom");
    wall(0, 0, 0, 1, 0, 0, "left");
    wall(bx, 0, 0, -1, 0, 0, "right");
    if (!planar) { wall(0, 0, 0, 0, 0, 1, "back"); wall(0, 0, bz, 0, 0, -1, "front"); }
    m.domain_lo[0] = -0.1 * bx; m.domain_hi[0] = 1.1 * bx;
    // the box has no lid: grains falling from its top can bounce above it (seen: 0.11 by), so
    // the domain leaves them room
    m.domain_lo[1] = -0.1 * by; m.domain_hi[1] = 3.0 * by;
    m.domain_lo[2] = planar ? -gp.r_hi : -0.1 * bz; m.domain_hi[2] = planar ? gp.r_hi : 1.1 * bz;
    const std::string err = dem::finalize_model(m);
    if (!err.empty()) return err;
    S_ = dem::EarthPressureScene{};
    S_.push = m;
    S_.settle = m;
    S_.wall = 1;
    S_.d50 = gp.r_lo + gp.r_hi;
    S_.layer_depth = S_.d50;
    dem::init_state(m, S_.state);
    S_.state.x = g.x; S_.state.y = g.y; S_.state.z = g.z;
    for (std::size_t i = 0; i < m.size(); ++i) S_.free_grains.push_back(static_cast<uint32_t>(i));
    box_duration_ = p["duration"].get<double>();
    region_[0] = 0; region_[1] = bx; region_[2] = 0; region_[3] = by;
    return "";
  }
  dem::EarthPressureParams ep;
  ep.d50 = p["d50"]; ep.count = p["count"].get<std::size_t>();
  ep.length = p["length"]; ep.height = p["height"];
  ep.wall_velocity = p["wall_velocity"];
  ep.passive = p["mode"] == "passive";
  ep.u_over_h_end = p["u_over_h_end"];
  ep.seed = p["seed"].get<uint64_t>();
  const std::string b = p["boundary"];
  ep.boundary = b == "no_slip" ? dem::Boundary::kNoSlip : b == "frictional" ? dem::Boundary::kFrictional
                                                                           : dem::Boundary::kRoughGrains;
  ep.wall_friction_deg = p["wall_friction_deg"];
  ep.settle_friction_deg = p["settle_friction_deg"];
  ep.settle_damping = p["settle_damping"];
  ep.wall_grain_clearance = p["wall_grain_clearance"];
  ep.side_walls_depth = p.value("layer", std::string("planar")) == "walls"
                            ? p.value("layer_depth", 1.5) * ep.d50 : 0.0;
  ep.bottom_grain_diameter = p["bottom_grain_diameter"];
  ep.material = material_from(p["material"]);
  ep.numerics = numerics_from(n);
  gamma_ = p["gamma"];
  const std::string packing = p["packing"];
  if (!packing.empty()) {
    Packing pk;
    std::string err;
    // a result file gives its last frame: the body where that run ended
    if (!read_packing(packing, &pk, &err, -1)) return "params.packing: " + err;
    if (is_result_file(packing) && ep.side_walls_depth > 0)
      return "params.packing: a result file holds the grains' x and y only; a layer between side "
             "walls needs their z too: give a CSV x,y,z,r";
    ep.given_x = pk.x; ep.given_y = pk.y; ep.given_z = pk.z; ep.given_r = pk.r;
  }
  ep_ = ep;
  const std::string err = dem::build_earth_pressure(ep, &S_);
  if (!err.empty()) return err;
  // contact-count region: a 0.25 h square in the middle of the body (the paper's Fig. 7B zoom)
  region_[0] = 0.35 * ep.length; region_[1] = region_[0] + 0.25 * ep.height;
  region_[2] = 0.25 * ep.height; region_[3] = region_[2] + 0.25 * ep.height;
  return "";
}

std::string Runner::settle() {
  dem::State& s = S_.state;
  const json& p = job_["params"];
  const double tmax = p["settle_max_time"], crit = p["settle_max_unbalanced"];
  const double gfac = p["settle_gravity_factor"];
  // stage 0: deposition under gravity x settle_gravity_factor (time scales as 1/sqrt(g), the
  // packing geometry hardly depends on g for such stiff contacts); stage 1: equilibrium at 1 g
  dem::Model heavy = S_.settle;
  for (double& g : heavy.gravity) g *= gfac;
  if (gfac == 1.0 && settle_stage_ == 0) settle_stage_ = 1;
  const int gi = S_.settle.numerics.guard_interval;
  if (s.step == 0) dem::choose_time_step(settle_stage_ == 0 ? heavy : S_.settle, s);
  while (true) {
    dem::Model& m = settle_stage_ == 0 ? heavy : S_.settle;
    std::string err = chunk(m, gi);
    if (!err.empty()) return "settling: " + err;
    if (cancelled()) return "";
    // follow the stiffness estimate as contacts form (on a step count, so that a resumed run
    // makes the same choices)
    if (s.step % (20 * gi) == 0) dem::choose_time_step(m, s);
    const double ub = dem::unbalanced_force(m, s);
    // equilibrium: YADE's unbalanced-force ratio below the criterion, and a mean coordination
    // number of at least 3 (grains still falling have few contacts, and a few violent impacts
    // can make the ratio small), checked after 0.05 s
    int64_t wc = 0;
    for (double f : s.wall_pairs.fn) wc += f > 0;
    const double z = 2.0 * double(s.contacts + wc) / std::max<std::size_t>(1, S_.free_grains.size());
    const bool eq = s.time > 0.05 && ub < crit && z >= 3.0;
    progress("settle", s.time / tmax);
    checkpoint();
    if (settle_stage_ == 0 && (eq || s.time >= tmax)) {
      settle_stage_ = 1;  // deposited: now find the equilibrium under the real gravity
      continue;
    }
    if (eq || s.time >= tmax) {
      const dem::BodyMeasure b = dem::measure_body(S_, m, s);
      if (!trimmed_ && p["trim_to_height"].get<bool>() && b.top > S_.h + 0.25 * S_.d50) {
        // the body must not stand higher than the wall: remove the grains whose centres lie
        // above h, and settle the rest again (they are nearly at rest already)
        trim_x_.clear(); trim_y_.clear(); trim_z_.clear(); trim_r_.clear();
        for (uint32_t i : S_.free_grains)
          if (s.y[i] <= S_.h) {
            trim_x_.push_back(s.x[i]); trim_y_.push_back(s.y[i]); trim_z_.push_back(s.z[i]);
            trim_r_.push_back(S_.push.radius[i]);
          }
        trimmed_ = true;
        removed_ = static_cast<int64_t>(S_.free_grains.size() - trim_r_.size());
        const std::string e = rebuild_trimmed();
        if (!e.empty()) return e;
        dem::choose_time_step(m, s);
        guard_ = dem::GuardState{};
        continue;
      }
      const double ke = dem::kinetic_energy(m, s);
      settle_info_ = {{"time_s", fin(s.time)}, {"steps", total_steps_}, {"unbalanced", fin(ub)},
                      {"kinetic_energy_J", fin(ke)}, {"coordination", fin(z)},
                      {"reached_equilibrium", eq}, {"height_m", fin(b.top)}, {"e0_3d", fin(b.e3d)},
                      {"e0_2d", fin(b.e2d)}, {"contacts", s.contacts},
                      {"grains", S_.free_grains.size()}, {"grains_removed_above_h", removed_}};
      return "";
    }
  }
}

std::string Runner::rebuild_trimmed() {
  ep_.given_x = trim_x_; ep_.given_y = trim_y_; ep_.given_z = trim_z_; ep_.given_r = trim_r_;
  const std::string err = dem::build_earth_pressure(ep_, &S_);
  if (!err.empty()) return "trimming: " + err;
  const int threads = S_.push.numerics.threads;
  S_.settle.numerics.threads = S_.push.numerics.threads = threads_ > 0 ? threads_ : threads;
  return "";
}

std::string Runner::push() {
  dem::State& s = S_.state;
  dem::Model& m = S_.push;
  const json& p = job_["params"];
  const double v = p["wall_velocity"].get<double>() * mode_sign();
  wall_ramp_ = p.value("wall_ramp", 0.0);  // absent in jobs checkpointed before it existed
  const double end = p["u_over_h_end"];
  const double every = job_["output"]["series_every"], fevery = job_["output"]["frame_every"];
  const int gi = m.numerics.guard_interval;
  if (rot_ref_.empty()) {  // start of the push
    rot_ref_ = s.rot_z;
    fx_prev_ = s.x; fy_prev_ = s.y;
    dem::set_skin(m, s, dem::push_skin(m));
    dem::choose_time_step(m, s);
    s.wall_vx[S_.wall] = v * ramp(0);
    for (double u = fevery; fevery > 0 && u < end + 1e-12; u += fevery) frame_marks_.push_back(u);
    std::sort(frame_marks_.begin(), frame_marks_.end());
    frame_marks_.erase(std::unique(frame_marks_.begin(), frame_marks_.end(),
                                   [](double a, double b) { return std::abs(a - b) < 1e-9; }),
                       frame_marks_.end());
    record(m);
    take_frame(m);  // frame 0: the settled packing
    next_sample_ = every;
  }
  while (u_over_h() < end - 1e-12) {
    // steps to the next sample (series or frame), at most a guard interval
    const double target = std::min({next_sample_, end,
                                    frame_marks_.empty() ? 1e9 : frame_marks_.front()});
    const double du = (target - u_over_h()) * S_.h;
    int64_t n = static_cast<int64_t>(std::ceil(du / (std::abs(v) * s.dt) - 1e-9));
    n = std::max<int64_t>(1, std::min<int64_t>(n, gi));
    advance(m, n, [&](dem::State& st) { st.wall_vx[S_.wall] = v * ramp(u_over_h()); });
    total_steps_ += n;
    const bool guard_now = s.step % gi < n;
    if (guard_now) {
      std::string err = dem::check_stability(m, s, guard_);
      if (!err.empty()) return "push: " + err;
    }
    // the sample and frames of this step before a stop or a checkpoint, which then hold them: a
    // run resumed from there goes on exactly as one that never stopped
    const double u = u_over_h();
    if (u >= next_sample_ - 1e-12) {
      record(m);
      while (next_sample_ <= u + 1e-12) next_sample_ += every;
    }
    while (!frame_marks_.empty() && u >= frame_marks_.front() - 1e-9) {
      frame_marks_.erase(frame_marks_.begin());
      take_frame(m);
    }
    deliver_frames();
    if (guard_now) {
      if (cancelled()) return "";
      progress("push", u_over_h() / end);
      checkpoint();
    }
  }
  s.wall_vx[S_.wall] = 0;
  return "";
}

std::string Runner::run_box() {
  dem::State& s = S_.state;
  dem::Model& m = S_.push;
  const double every = job_["output"]["series_every"];
  const int gi = m.numerics.guard_interval;
  if (s.step == 0) {
    dem::choose_time_step(m, s);
    record(m);
    next_sample_ = every;
  }
  while (s.time < box_duration_) {
    std::string err = chunk(m, gi);
    if (!err.empty()) return err;
    if (s.step % (20 * gi) == 0) dem::choose_time_step(m, s);
    // this chunk's sample and frames before a stop or a checkpoint (as in push())
    if (s.time >= next_sample_) {
      record(m);
      while (next_sample_ <= s.time) next_sample_ += every;
    }
    while (!frame_marks_.empty() && s.time >= frame_marks_.front()) {
      frame_marks_.erase(frame_marks_.begin());
      take_frame(m);
    }
    deliver_frames();
    if (cancelled()) return "";
    progress("run", s.time / box_duration_);
    checkpoint();
  }
  take_frame(m);
  return "";
}

void Runner::checkpoint(bool force) {
  if (opt_.checkpoint_interval_s <= 0 && !force) return;
  const auto now = Clock::now();
  if (!force && now - last_ckpt_ < std::chrono::duration<double>(opt_.checkpoint_interval_s)) return;
  last_ckpt_ = now;
  ScopedTimer timer(output_s_);
  finish_output();  // the checkpoint lists the frames taken so far,
  sync_outputs();   // and they must survive a crash with it
  json meta = {{"phase", phase_}, {"next_frame", next_frame_}, {"frame_index", frame_index_},
               {"next_sample", next_sample_}, {"frame_marks", frame_marks_},
               {"settle", settle_info_}, {"total_steps", total_steps_},
               {"wall_s", wall_s_ + std::chrono::duration<double>(now - t0_).count()},
               {"settle_s", settle_s_ + (phase_ == 0 ? elapsed() - settle_from_ : 0.0)},
               {"output_s", output_s_}, {"output_background_s", background_s_ + output_.busy_s()},
               {"series", series_.cols}, {"guard_ke", guard_.ke_prev}, {"guard_n", guard_.growth_checks},
               {"guard_budget", guard_.work_budget}, {"guard_eref", guard_.e_ref},
               {"trimmed", trimmed_}, {"settle_stage", settle_stage_}, {"removed", removed_}, {"trim_x", trim_x_}, {"trim_y", trim_y_},
               {"trim_r", trim_r_}, {"trim_z", trim_z_}};
  const std::string state = dem::serialize_state(S_.state);
  auto vec = [](const std::vector<double>& v) {
    return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
  };
  const std::string m = meta.dump();
  // layout: 5 sizes, the meta JSON, the engine state, then three arrays of doubles
  uint64_t sizes[5] = {m.size(), state.size(), rot_ref_.size(), fx_prev_.size(), fy_prev_.size()};
  std::string out(reinterpret_cast<const char*>(sizes), sizeof sizes);
  out += m + state + vec(rot_ref_) + vec(fx_prev_) + vec(fy_prev_);
  write_atomic(opt_.out_dir + "/checkpoint.bin", out);
}

bool Runner::restore() {
  std::string in;
  if (!read_file(opt_.out_dir + "/checkpoint.bin", &in) || in.size() < 40) return false;
  uint64_t sizes[5];
  std::memcpy(sizes, in.data(), sizeof sizes);
  std::size_t pos = sizeof sizes;
  const uint64_t need = sizes[0] + sizes[1] + 8 * (sizes[2] + sizes[3] + sizes[4]);
  if (in.size() != pos + need) return false;
  json meta = json::parse(in.substr(pos, sizes[0]), nullptr, false);
  if (meta.is_discarded()) return false;
  pos += sizes[0];
  settle_stage_ = meta.value("settle_stage", 0);
  if (meta.value("trimmed", false)) {  // the run had removed grains above h: rebuild that scene
    trimmed_ = true;
    removed_ = meta["removed"];
    trim_x_ = meta["trim_x"].get<std::vector<double>>();
    trim_y_ = meta["trim_y"].get<std::vector<double>>();
    trim_r_ = meta["trim_r"].get<std::vector<double>>();
    // absent in checkpoints written before the layer between side walls (planar: z = 0)
    trim_z_ = meta.value("trim_z", std::vector<double>(trim_r_.size(), 0.0));
    if (!rebuild_trimmed().empty()) return false;
  }
  dem::State st = S_.state;
  if (!dem::deserialize_state(in.substr(pos, sizes[1]), st)) return false;
  if (st.x.size() != S_.state.x.size()) return false;
  pos += sizes[1];
  auto take = [&](std::vector<double>& v, uint64_t n) {
    v.resize(n);
    if (n > 0) std::memcpy(v.data(), in.data() + pos, n * 8);  // an empty vector's data() may be null
    pos += n * 8;
  };
  take(rot_ref_, sizes[2]); take(fx_prev_, sizes[3]); take(fy_prev_, sizes[4]);
  S_.state = st;
  phase_ = meta["phase"]; next_frame_ = meta["next_frame"]; frame_index_ = meta["frame_index"];
  next_sample_ = meta["next_sample"]; frame_marks_ = meta["frame_marks"].get<std::vector<double>>();
  settle_info_ = meta["settle"]; total_steps_ = meta["total_steps"]; wall_s_ = meta["wall_s"];
  settle_s_ = meta.value("settle_s", 0.0); output_s_ = meta.value("output_s", 0.0);
  background_s_ = meta.value("output_background_s", 0.0);
  series_.cols = meta["series"].get<std::vector<std::vector<double>>>();
  guard_.ke_prev = meta["guard_ke"]; guard_.growth_checks = meta["guard_n"];
  guard_.work_budget = meta.value("guard_budget", 0.0); guard_.e_ref = meta.value("guard_eref", -1.0);
  return true;
}

RunResult Runner::run() {
  RunResult res;
  if (!make_dirs(opt_.out_dir + "/frames")) {
    res.error = "cannot create the output folder " + opt_.out_dir;
    return res;
  }
  if (opt_.resume) {  // a checkpoint continues only the job that wrote it
    std::string prev;
    if (read_file(opt_.out_dir + "/job.json", &prev)) {
      const json pj = json::parse(prev, nullptr, false);
      // normalised again, so that a job written before a field existed matches with its default
      if (!pj.is_discarded() && normalize_job(pj) != job_) {
        res.error = "cannot resume: " + opt_.out_dir + " holds a different job (its job.json)";
        return res;
      }
    }
  }
  write_atomic(opt_.out_dir + "/job.json", job_.dump(2));
  std::string err = setup();
  if (!err.empty()) { res.error = err; return res; }
  // the runner's choice (numerics.threads = 0): the threads it was given, but one thread below
  // 2,000 grains, where a second thread gains nothing (docs/benchmarks_throughput.csv: 1,000
  // grains in a layer 54.5 M particle-steps/s on two threads against 55.0 M on one; the 2,800 of
  // the seed scene 52 M against 38 M). The result does not depend on it: the step is bitwise the same for any
  // thread count.
  constexpr std::size_t kParallelFrom = 2000;
  const int threads = job_["numerics"]["threads"].get<int>() > 0
                          ? job_["numerics"]["threads"].get<int>()
                          : (S_.push.size() < kParallelFrom ? 1 : std::max(1, opt_.threads));
  S_.settle.numerics.threads = S_.push.numerics.threads = threads;
  threads_ = threads;
  // threads of the runner's choice: one or all of them, whichever runs faster now (the machine
  // may be busy with other work: thread_chooser.h)
  adapt_ = job_["numerics"]["threads"].get<int>() <= 0 && threads > 1;
  chooser_ = ThreadChooser(threads);
  bool resumed = false;
  if (opt_.resume) resumed = restore();
  try {
    if (!box_) {
      if (phase_ == 0) {
        settle_from_ = elapsed();
        err = settle();
        settle_s_ += elapsed() - settle_from_;
        if (err.empty() && !cancelled()) phase_ = 1;
      }
      if (err.empty() && !cancelled() && phase_ == 1) {
        err = push();
        if (err.empty() && !cancelled()) phase_ = 2;
      }
    } else {
      err = run_box();
      if (err.empty() && !cancelled()) phase_ = 2;
    }
    ScopedTimer timer(output_s_);
    finish_output();  // before series.json is written here, and the summary reads frame_index_
    write_atomic(opt_.out_dir + "/series.json", series_.to_text());
  } catch (const OutputError& e) {
    // a frame could not be written: the job fails with the path (and with the engine's error if
    // there was one too); the frames written before it keep their files and events. No
    // checkpoint: the frame index would have a hole
    deliver_frames();
    write_atomic(opt_.out_dir + "/series.json", series_.to_text());
    res.status = RunResult::Status::kFailed;
    res.error = (err.empty() ? "" : err + "; and ") + "output: " + e.what();
    return res;
  }
  const double el = wall_s_ + std::chrono::duration<double>(Clock::now() - t0_).count();
  if (!err.empty()) {
    res.status = RunResult::Status::kFailed;
    res.error = err;
    checkpoint(true);
    return res;
  }
  if (cancelled()) {
    res.status = RunResult::Status::kCancelled;
    checkpoint(true);  // keep what was done so far: a retry or restart resumes from here
    return res;
  }
  // summary
  const std::size_t n = S_.push.size();
  json sum = {{"steps", total_steps_}, {"particles", n}, {"wall_s", fin(el)},
              {"particle_steps_per_s", el > 0 ? fin(total_steps_ * double(n) / el) : 0.0},
              {"step_variant", dem::step_variant(S_.push)}, {"threads", threads},
              {"thread_choice", adapt_ ? json{{"steps_on_1", chooser_.steps_on_one()},
                                              {"steps_on_max", chooser_.steps_on_max()},
                                              {"switches", chooser_.switches()}}
                                       : json(nullptr)},
              {"omp_env", omp_env()},
              {"dt_s", fin(S_.state.dt)}, {"resumed", resumed}, {"frames", next_frame_}};
  if (!box_) {
    const auto& uh = series_.cols[0];
    const auto& Kc = series_.cols[1];
    const auto& ct = series_.cols[4];
    double kmax = 0, ukmax = 0, res_sum = 0;
    int res_n = 0;
    for (std::size_t r = 0; r < uh.size(); ++r) {
      if (Kc[r] > kmax) { kmax = Kc[r]; ukmax = uh[r]; }
      if (uh[r] >= 0.10 - 1e-9 && uh[r] <= 0.15 + 1e-9) { res_sum += Kc[r]; ++res_n; }
    }
    sum["K_max"] = fin(kmax);
    sum["u_over_h_at_K_max"] = fin(ukmax);
    sum["K_residual"] = res_n ? fin(res_sum / res_n) : 0.0;
    sum["contacts_start"] = ct.empty() ? 0.0 : ct.front();
    sum["contacts_end"] = ct.empty() ? 0.0 : ct.back();
    sum["settle"] = settle_info_;
    sum["e0"] = settle_info_.value("e0_3d", 0.0);
    sum["e0_definition"] = "e = (body area x layer depth d50 - grain volume) / grain volume";
    // inertial number I = gamma_dot d50 sqrt(rho / p) (rho the inertial density, x mass_scaling) with gamma_dot = v / h and p the mean
    // geostatic pressure gamma h / 2 (GDR MiDi 2004)
    const double v = job_["params"]["wall_velocity"];
    const double pr = gamma_ * S_.h / 2;
    sum["inertial_number"] = fin(v / S_.h * S_.d50 * std::sqrt(S_.push.material.density * S_.push.numerics.mass_scaling / pr));
    if (!frame_index_.empty()) sum["shear_final"] = frame_index_.back()["shear"];
  }
  // the complete result file (timed as output too), after the frames' files are made durable
  const double result_from = elapsed();
  sync_outputs();
  auto timing = [&](double result_s) {
    const double total = el + result_s;
    // analysis_output: what the run waited for (series samples, taking frames, the frames
    // written between chunks, checkpoints, the last frames); the frames beside the steps took
    // the output thread analysis_output_background of its own time
    json tm = {{"analysis_output", fin(output_s_)}, {"result_file", fin(result_s)},
               {"analysis_output_background", fin(background_s_ + output_.busy_s())},
               {"total", fin(total)}};
    if (box_) {
      tm["run"] = fin(el);
    } else {
      tm["settle"] = fin(settle_s_);
      tm["push"] = fin(el - settle_s_);
    }
    sum["timing_s"] = tm;
    // the share of the run spent waiting for analysis and output rather than stepping (the
    // output thread's own time, beside the steps, is not in it: analysis_output_background)
    sum["analysis_output_fraction"] = total > 0 ? fin((output_s_ + result_s) / total) : 0.0;
  };
  auto fail = [&](const std::string& e) {
    timing(elapsed() - result_from);
    write_atomic(opt_.out_dir + "/summary.json", sum.dump(2));
    res.error = e;
    return res;
  };
  {
    ResultWriter w;
    std::string werr;
    if (!w.open(opt_.out_dir + "/result.h5", &werr)) return fail("result file: " + werr);
    w.write_job(job_.dump());
    for (const json& entry : frame_index_) {
      dem::Frame f;
      const std::string dir = frame_dir(opt_.out_dir, entry["frame"]);
      const auto kept = frames_.find(entry["frame"].get<int>());
      if (kept != frames_.end()) f = std::move(kept->second);
      else if (!load_frame(dir, entry, &f)) return fail("result file: cannot read back frame " + dir);
      // the analysis made when the frame was taken; a frame of an earlier attempt (a resumed
      // run) is analysed again from its files: the same input, so the same result
      const auto cached = extras_.find(f.index);
      if (cached != extras_.end()) {
        w.write_frame(f, cached->second);
        continue;
      }
      const json& b = entry["body"];
      Analysis a = analyse_frame(f, dem::Rect{b[0], b[1], b[2], b[3]}, S_.d50,
                                 job_["output"]["window"], job_["output"]["stride"], S_.h,
                                 mode_sign(), threads_);
      w.write_frame(f, a.extras);
    }
    ResultSeries rs{series_.names, series_.units, series_.cols};
    w.write_series(rs);
    timing(elapsed() - result_from);
    w.write_summary(sum.dump());
    if (!w.close(&werr)) return fail("result file: " + werr);
  }
  write_atomic(opt_.out_dir + "/summary.json", sum.dump(2));
  std::remove((opt_.out_dir + "/checkpoint.bin").c_str());
  progress(box_ ? "run" : "push", 1.0, true);
  res.status = RunResult::Status::kSucceeded;
  res.summary = sum;
  return res;
}

}  // namespace

RunResult run_job(const json& job, const RunOptions& options, const RunCallbacks& callbacks) {
  try {
    const auto errs = validate_job(job);
    if (!errs.empty()) {
      RunResult r;
      r.error = "invalid job: " + errs.front().pointer + " " + errs.front().message;
      return r;
    }
    Runner runner(job, options, callbacks);
    return runner.run();
  } catch (const std::exception& e) {
    RunResult r;
    r.error = std::string("internal error: ") + e.what();
    return r;
  }
}

}  // namespace api
