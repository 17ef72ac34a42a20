// run_loop.cc: see run_loop.h.
#include "api/run_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "api/checkpoint.h"
#include "api/file_io.h"
#include "api/job_schema.h"
#include "api/prepared_cache.h"
#include "api/run_summary.h"
#include "core/state_io.h"

namespace api {

using nlohmann::json;

RunLoop::RunLoop(json job, const RunOptions& opt, const RunCallbacks& cb,
                 std::unique_ptr<SceneDriver> driver)
    : job_(std::move(job)), opt_(opt), cb_(cb), driver_(std::move(driver)),
      frames_(opt.out_dir, cb.on_frame) {
  for (double v : job_["output"]["frames_at"]) frame_marks_.push_back(v);
}

double RunLoop::phase_time(std::size_t k) const {
  const double running = k == phase_ && phase_from_ >= 0 ? elapsed() - phase_from_ : 0.0;
  return (k < phase_s_.size() ? phase_s_[k] : 0.0) + running;
}

void RunLoop::progress(double frac, bool force) {
  const auto now = RunClock::now();
  if (!force && now - last_progress_ < std::chrono::milliseconds(250)) return;
  last_progress_ = now;
  if (!cb_.on_progress) return;
  const auto& phases = driver_->phases();
  const std::size_t k = std::min(phase_, phases.size() - 1);
  const double el = wall_s_ + std::chrono::duration<double>(now - t0_).count();
  const dem::State& s = driver_->state();
  json p = {{"phase", phases[k].name}, {"progress", fin(std::min(1.0, std::max(0.0, frac)))},
            {"step", total_steps_}, {"time_s", fin(s.time)},
            {"contacts", s.contacts}, {"elapsed_s", fin(el)}};
  driver_->add_progress(p);
  if (progress_note_.is_object()) p.update(progress_note_);
  // the overall fraction: the phases before this one count in full
  double overall = 0;
  for (std::size_t j = 0; j < k; ++j) overall += phases[j].share;
  overall += phases[k].share * std::min(1.0, std::max(0.0, frac));
  p["overall"] = fin(overall);
  // ETA from the rate of this attempt's progress since its phase began here: a phase skipped
  // (a reused packing) or done in an earlier attempt (a resumed run) took none of this
  // attempt's time; -1 (unknown) until the phase has moved 0.1% of the job
  if (progress_phase_from_ != phase_from_) {
    progress_phase_from_ = phase_from_;
    overall_from_ = overall;
    el_from_ = el;
  }
  const double moved = overall - overall_from_;
  p["eta_s"] = moved > 1e-3 ? fin((el - el_from_) * (1 - overall) / moved) : -1.0;
  p["particle_steps_per_s"] = el > 0 ? fin(total_steps_ * double(driver_->model().size()) / el) : 0.0;
  cb_.on_progress(p);
}

void RunLoop::advance(dem::Model& m, int64_t n, const dem::StepHook& hook) {
  int t = adapt_ ? chooser_.next() : threads_;
  // while a frame's analyses and texts run, the run's own choice of threads leaves them a core
  // (not while the output thread only waits for the disk, in its syncfs; a team
  // that shares its cores with another thread waits at every step: thread_chooser.h); the
  // chooser is not told of these runs. The step is bitwise the same on any count.
  const bool yield_core = adapt_ && t > 1 && frames_.computing();
  if (yield_core) --t;
  m.numerics.threads = t;
  const auto t0 = RunClock::now();
  dem::steps(m, driver_->state(), n, hook);
  if (adapt_ && !yield_core)
    chooser_.report(t, n, std::chrono::duration<double>(RunClock::now() - t0).count());
  total_steps_ += n;
}

std::string RunLoop::chunk(dem::Model& m, int64_t n) {
  advance(m, n);
  return check_guard(m);
}

std::string RunLoop::check_guard(const dem::Model& m) {
  return dem::check_stability(m, driver_->state(), guard_);
}

double RunLoop::next_mark() const {
  return std::min(next_sample_, frame_marks_.empty() ? 1e9 : frame_marks_.front());
}

void RunLoop::add_frame_marks(double every, double end) {
  for (double u = every; every > 0 && u < end + 1e-12; u += every) frame_marks_.push_back(u);
  std::sort(frame_marks_.begin(), frame_marks_.end());
  frame_marks_.erase(std::unique(frame_marks_.begin(), frame_marks_.end(),
                                 [](double a, double b) { return std::abs(a - b) < 1e-9; }),
                     frame_marks_.end());
}

void RunLoop::observe(const dem::Model& m, double x, double every, double sample_tol,
                      double frame_tol) {
  // the sample and frames of this step before a stop or a checkpoint, which then hold them: a
  // run resumed from there goes on exactly as one that never stopped
  if (x >= next_sample_ - sample_tol) {
    record(m);
    while (next_sample_ <= x + sample_tol) next_sample_ += every;
  }
  while (!frame_marks_.empty() && x >= frame_marks_.front() - frame_tol) {
    frame_marks_.erase(frame_marks_.begin());
    take_frame(m);
  }
  frames_.deliver();
}

void RunLoop::record(const dem::Model& m) {
  ScopedTimer timer(output_s_);
  const dem::State& s = driver_->state();
  // contacts in the scene's region, without branches: this runs at every sample
  const dem::Rect r = driver_->contact_region();
  const double x0 = r.x0, x1 = r.x1, y0 = r.y0, y1 = r.y1;
  int64_t region = 0;
  const dem::PairList& P = s.pairs;
  const double* sx = s.x.data();
  const double* sy = s.y.data();
  const double* fn = P.fn.data();
  const uint32_t* pi = P.i.data();
#pragma omp simd reduction(+ : region)
  for (std::size_t k = 0; k < P.size(); ++k) {
    const double x = sx[pi[k]], y = sy[pi[k]];
    region += (fn[k] > 0) & (x >= x0) & (x < x1) & (y >= y0) & (y < y1);
  }
  std::vector<double> row;
  row.reserve(series_->cols.size());
  driver_->sample(row);
  for (double v : {double(s.contacts), double(region), dem::kinetic_energy(m, s),
                   dem::unbalanced_force(m, s), s.dt, double(s.step), s.time, elapsed()})
    row.push_back(v);
  series_->add(row);
}

void RunLoop::take_frame(const dem::Model& m) {
  ScopedTimer timer(output_s_);  // the run's wait for its output: the copy, and a full queue
  auto f = std::make_shared<dem::Frame>(make_frame(m, driver_->state(), driver_->free_grains(),
                                                   next_frame_, driver_->frame_position(),
                                                   driver_->layer_depth(), baseline_));
  const dem::Rect body = driver_->body(m);
  ++next_frame_;
  // the series so far, rendered here (JsonTable renders each row once, on this thread)
  auto series = std::make_shared<std::string>(series_->to_text());
  FrameSettings fs = driver_->frame_settings();
  fs.window = job_["output"]["window"].get<double>();
  fs.stride = job_["output"]["stride"].get<double>();
  // Where the steps run on one thread, or on all cores but not much faster than on one, the
  // analyses and files go to the output thread, in the order the frames were taken, and the run
  // steps on meanwhile (output_thread.h). Where all cores step much faster, a frame is analysed
  // and written here on the job's threads: a core given to the output thread then costs the
  // steps more than the frame holds them up (docs/performance.md, "Time to solution").
  constexpr double kBesideBelowGain = 1.5;
  const int t = adapt_ ? chooser_.next() : threads_;
  const double gain = adapt_ ? chooser_.gain() : 0.0;
  fs.beside = t <= 1 || (gain > 0 && gain < kBesideBelowGain);
  if (fs.beside) {
    frames_.post(f, body, fs, series);
    return;
  }
  fs.threads = t;
  frames_.write_here(*f, body, fs, *series);
}

void RunLoop::checkpoint(bool force) {
  if (opt_.checkpoint_interval_s <= 0 && !force) return;
  const auto now = RunClock::now();
  if (!force && now - last_ckpt_ < std::chrono::duration<double>(opt_.checkpoint_interval_s)) return;
  last_ckpt_ = now;
  ScopedTimer timer(output_s_);
  frames_.finish();  // the checkpoint lists the frames taken so far,
  frames_.sync();    // and they must survive a crash with it
  write_checkpoint(opt_.out_dir + "/checkpoint.bin", snapshot(now));
}

Checkpoint RunLoop::snapshot(RunClock::time_point now) const {
  Checkpoint c;
  std::vector<double> phase_s;
  for (std::size_t k = 0; k < driver_->phases().size(); ++k) phase_s.push_back(phase_time(k));
  c.meta = {{"phase", phase_}, {"next_frame", next_frame_}, {"frame_index", frames_.index()},
            {"next_sample", next_sample_}, {"frame_marks", frame_marks_},
            {"total_steps", total_steps_},
            {"wall_s", wall_s_ + std::chrono::duration<double>(now - t0_).count()},
            {"phase_s", phase_s}, {"output_s", output_s_},
            {"output_background_s", background_s_ + frames_.busy_s()},
            {"series", series_->cols}};
  save_engine(c.meta);
  driver_->save(c.meta);
  c.state = dem::serialize_state(driver_->state());
  c.baseline = baseline_;
  return c;
}

void RunLoop::save_engine(json& meta) const {
  meta["guard_ke"] = guard_.ke_prev;
  meta["guard_n"] = guard_.growth_checks;
  meta["guard_budget"] = guard_.work_budget;
  meta["guard_eref"] = guard_.e_ref;
}

bool RunLoop::restore_engine(const Checkpoint& c) {
  const json& meta = c.meta;
  if (!driver_->restore(meta)) return false;
  dem::State st = driver_->state();
  if (!dem::deserialize_state(c.state, st)) return false;
  if (st.x.size() != driver_->state().x.size()) return false;
  driver_->state() = st;
  guard_.ke_prev = meta.at("guard_ke");
  guard_.growth_checks = meta.at("guard_n");
  guard_.work_budget = meta.value("guard_budget", 0.0);
  guard_.e_ref = meta.value("guard_eref", -1.0);
  return true;
}

bool RunLoop::restore() {
  Checkpoint c;
  if (!read_checkpoint(opt_.out_dir + "/checkpoint.bin", &c)) return false;
  if (!restore_engine(c)) return false;
  const json& meta = c.meta;
  baseline_ = c.baseline;
  phase_ = meta.at("phase");
  next_frame_ = meta.at("next_frame");
  frames_.set_index(meta.at("frame_index"));
  next_sample_ = meta.at("next_sample");
  frame_marks_ = meta.at("frame_marks").get<std::vector<double>>();
  total_steps_ = meta.at("total_steps");
  wall_s_ = meta.at("wall_s");
  phase_s_ = meta.value("phase_s", std::vector<double>{});
  output_s_ = meta.value("output_s", 0.0);
  background_s_ = meta.value("output_background_s", 0.0);
  series_->cols = meta.at("series").get<std::vector<std::vector<double>>>();
  return true;
}

// The prepared state (prepared_cache.h): where an earlier job of the same preparation stored
// one, the run starts from it, after the preparation phases, with its own counters (its steps
// and wall time are its own; the state's step and time go on from the preparation's).
bool RunLoop::reuse_prepared() {
  const int n = driver_->prepared_phases();
  if (n <= 0) return false;
  if (opt_.prepared_dir.empty() || !job_["numerics"].value("reuse_packing", true)) {
    prepared_ = {{"reused", false},
                 {"cache", opt_.prepared_dir.empty() ? "off" : "off for this job (numerics.reuse_packing)"}};
    return false;
  }
  key_ = prepared_key(job_["scene"].get<std::string>(), driver_->preparation_key(job_));
  prepared_ = {{"reused", false}, {"key", key_.id}};
  const PreparedCache cache(opt_.prepared_dir, opt_.prepared_max_bytes);
  Checkpoint c;
  json info;
  if (!cache.load(key_, &c, &info)) return false;
  // the entry read back whole and holds this key; a state that does not fit the scene built
  // (it cannot, short of a key that misses a field) is not used, and the job settles itself
  if (!restore_engine(c)) {
    // the scene may be half restored (a trimmed body rebuilt): build it afresh
    guard_ = dem::GuardState{};
    if (!driver_->build(job_, opt_.packing).empty()) throw std::runtime_error("cannot rebuild the scene");
    driver_->set_threads(threads_);
    prepared_["note"] = "the cached state did not fit the scene; settled again";
    return false;
  }
  phase_ = static_cast<std::size_t>(n);
  prepared_ = {{"reused", true}, {"key", key_.id}, {"from_job", info.value("from_job", "")},
               {"prepared_at", info.value("created_at", 0.0)}};
  return true;
}

void RunLoop::store_prepared() {
  if (key_.id.empty() || prepared_.value("reused", false)) return;
  ScopedTimer timer(output_s_);
  const PreparedCache cache(opt_.prepared_dir, opt_.prepared_max_bytes);
  const std::string err = cache.store(key_, snapshot(RunClock::now()),
                                      opt_.job_id.empty() ? opt_.out_dir : opt_.job_id);
  prepared_["stored"] = err.empty();
  if (!err.empty()) prepared_["note"] = "not stored: " + err;  // the job goes on regardless
}

void RunLoop::choose_threads() {
  // the run's choice (numerics.threads = 0): the threads it was given, but one thread below
  // 1,000 grains (the 1,000-grain triaxial job ran 1.48 times as fast on two threads of
  // independent cores: docs/performance.md, "The triaxial job"; where they are not, the
  // chooser below falls back to one). The result does not depend on it: the step is bitwise
  // the same for any thread count.
  constexpr std::size_t kParallelFrom = 1000;
  const int asked = job_["numerics"]["threads"].get<int>();
  const int threads = asked > 0 ? asked
                                : (driver_->model().size() < kParallelFrom ? 1
                                                                           : std::max(1, opt_.threads));
  driver_->set_threads(threads);
  threads_ = threads;
  // threads of the run's choice: one or all of them, whichever runs faster now (the machine
  // may be busy with other work: thread_chooser.h)
  adapt_ = asked <= 0 && threads > 1;
  chooser_ = ThreadChooser(threads);
}

RunResult RunLoop::run() {
  RunResult res;
  if (!make_dirs(opt_.out_dir + "/frames")) {
    res.error = "cannot create the output folder " + opt_.out_dir;
    return res;
  }
  if (opt_.resume) {  // a checkpoint continues only the job that wrote it
    std::string prev;
    if (read_file(opt_.out_dir + "/job.json", &prev)) {
      const json pj = json::parse(prev, nullptr, false);
      // normalised again, so that a job.json without a field that has a default matches
      if (!pj.is_discarded() && normalize_job(pj) != job_) {
        res.error = "cannot resume: " + opt_.out_dir + " holds a different job (its job.json)";
        return res;
      }
    }
  }
  write_atomic(opt_.out_dir + "/job.json", job_.dump(2));
  std::string err = driver_->build(job_, opt_.packing);
  if (!err.empty()) { res.error = err; return res; }
  series_ = std::make_unique<Series>(driver_->columns());
  choose_threads();
  const bool resumed = opt_.resume && restore();
  const auto& phases = driver_->phases();
  phase_s_.resize(phases.size(), 0.0);
  if (!resumed && reuse_prepared()) {
    // one event that says so, at the end of the phases skipped
    --phase_;
    progress_note_ = {{"settled_packing", prepared_}};
    progress(1.0, true);
    progress_note_ = nullptr;
    ++phase_;
  }
  const std::size_t prepared_end = static_cast<std::size_t>(std::max(0, driver_->prepared_phases()));
  try {
    while (err.empty() && !cancelled() && phase_ < phases.size()) {
      phase_from_ = elapsed();
      err = driver_->run_phase(static_cast<int>(phase_), *this);
      phase_s_[phase_] += elapsed() - phase_from_;
      phase_from_ = -1;
      if (err.empty() && !cancelled()) {
        ++phase_;
        if (phase_ == prepared_end && !resumed) store_prepared();
      }
    }
    ScopedTimer timer(output_s_);
    frames_.finish();  // before series.json is written here, and the summary reads the index
    write_atomic(opt_.out_dir + "/series.json", series_->to_text());
  } catch (const OutputError& e) {
    // a frame could not be written: the job fails with the path (and with the engine's error if
    // there was one too); the frames written before it keep their files and events. No
    // checkpoint: the frame index would have a hole
    frames_.deliver();
    write_atomic(opt_.out_dir + "/series.json", series_->to_text());
    res.status = RunResult::Status::kFailed;
    res.error = (err.empty() ? "" : err + "; and ") + "output: " + e.what();
    return res;
  }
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
  return finish(std::move(res), resumed);
}

RunResult RunLoop::finish(RunResult res, bool resumed) {
  const double el = elapsed();
  const dem::Model& model = driver_->model();
  RunTotals t;
  t.steps = total_steps_;
  t.particles = model.size();
  t.wall_s = el;
  t.step_variant = dem::step_variant(model);
  t.threads = threads_;
  t.chooser = adapt_ ? &chooser_ : nullptr;
  t.dt_s = driver_->state().dt;
  t.resumed = resumed;
  t.frames = next_frame_;
  json sum = summary_json(t);
  driver_->add_summary(sum, *series_, frames_.index());
  if (driver_->prepared_phases() > 0) sum["settled_packing"] = prepared_;
  // the complete result file (timed as output too), after the frames' files are made durable
  const double result_from = elapsed();
  frames_.sync();
  const auto& phases = driver_->phases();
  auto timing = [&](double result_s) {
    RunTiming tm;
    for (std::size_t k = 0; k + 1 < phases.size(); ++k) {
      tm.phases.emplace_back(phases[k].name, phase_s_[k]);
      tm.before_last += phase_s_[k];
    }
    tm.last_phase = phases.back().name;
    tm.run_s = el;
    tm.output_s = output_s_;
    tm.result_s = result_s;
    tm.background_s = background_s_ + frames_.busy_s();
    add_timing(sum, tm);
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
    FrameSettings fs = driver_->frame_settings();
    fs.window = job_["output"]["window"].get<double>();
    fs.stride = job_["output"]["stride"].get<double>();
    fs.threads = threads_;
    if (!frames_.write_to(w, fs, &werr)) return fail("result file: " + werr);
    ResultSeries rs{series_->names, series_->units, series_->cols};
    w.write_series(rs);
    timing(elapsed() - result_from);
    w.write_summary(sum.dump());
    if (!w.close(&werr)) return fail("result file: " + werr);
  }
  write_atomic(opt_.out_dir + "/summary.json", sum.dump(2));
  std::remove((opt_.out_dir + "/checkpoint.bin").c_str());
  phase_ = phases.size() - 1;
  progress(1.0, true);
  res.status = RunResult::Status::kSucceeded;
  res.summary = sum;
  return res;
}

}  // namespace api
