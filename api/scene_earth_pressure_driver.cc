// scene_earth_pressure_driver.cc: the seed scene's driver: the layer of grains behind a
// retaining wall (core/scene_earth_pressure.h) settles under gravity, is trimmed to the wall's
// height, and is then pushed (passive) or released (active) by the wall; the series carry the
// wall's force and the earth-pressure coefficient K, the summary its peak and residual.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "api/file_io.h"
#include "api/k_error.h"
#include "api/packing_io.h"
#include "api/run_loop.h"
#include "api/run_support.h"
#include "api/scene_driver.h"
#include "api/scene_params.h"
#include "api/series.h"
#include "core/neighbor_list.h"
#include "core/scene_earth_pressure.h"

namespace api {
namespace {

using nlohmann::json;

// the residual window: K averaged over these wall displacements [u/h]
constexpr double kResidualFrom = 0.10, kResidualTo = 0.15;

class EarthPressureDriver : public SceneDriver {
 public:
  std::string build(const json& job, const PackingAccess& packing) override;
  dem::State& state() override { return S_.state; }
  const dem::Model& model() const override { return S_.push; }
  void set_threads(int threads) override {
    threads_ = threads;
    S_.settle.numerics.threads = S_.push.numerics.threads = threads;
  }

  const std::vector<Phase>& phases() const override {
    // settling counts as the first 20% of the job's progress
    static const std::vector<Phase> kPhases = {{"settle", 0.2}, {"push", 0.8}};
    return kPhases;
  }
  std::string run_phase(int k, RunLoop& loop) override {
    return k == 0 ? settle(loop) : push(loop);
  }

  std::vector<Column> columns() const override {
    return {{"u_over_h", "-"}, {"K", "-"}, {"wall_force_x", "N"}, {"wall_force_y", "N"}};
  }
  void sample(std::vector<double>& row) const override {
    const dem::State& s = S_.state;
    for (double v : {u_over_h(), K(), s.wall_fx[S_.wall], s.wall_fy[S_.wall]}) row.push_back(v);
  }
  dem::Rect contact_region() const override { return region_; }
  void add_progress(json& p) const override {
    p["u_over_h"] = fin(u_over_h());
    p["K"] = fin(K());
  }

  const std::vector<uint32_t>& free_grains() const override { return S_.free_grains; }
  double frame_position() const override { return u_over_h(); }
  double layer_depth() const override { return S_.layer_depth; }
  dem::Rect body(const dem::Model& m) const override {
    const double top = dem::measure_body(S_, m, S_.state).top;
    return dem::Rect{S_.x_inner + S_.state.wall_dx[S_.wall], S_.y_inner,
                     S_.push.walls[S_.far].point[0], top};
  }
  FrameSettings frame_settings() const override {
    FrameSettings fs;
    fs.d50 = S_.d50;
    fs.wall_top = S_.h;
    fs.curved_sense = mode_sign();
    return fs;
  }

  void add_summary(json& sum, const Series& series, const json& frame_index) const override;
  void save(json& meta) const override;
  bool restore(const json& meta) override;

  // The settled packing (the end of "settle") depends on the whole job but the wall's motion
  // (its speed, ramp and loading, the mode passive or active: the push reads them), the unit
  // weight (K's normalisation only), the output and the engine's thread count (the step is
  // bitwise the same on any count). u_over_h_end stays in: it sets the domain's extent.
  int prepared_phases() const override { return 1; }
  json preparation_key(const json& job) const override {
    json k = {{"params", job["params"]}, {"numerics", job["numerics"]}};
    for (const char* f : {"wall_velocity", "wall_ramp", "loading", "mode", "gamma"})
      k["params"].erase(f);
    // the accuracy preset's settings are in the job already (job_schema.cc: normalize_job); the
    // push's dampings are not the settling's (settle_damping, no dashpot: scene_earth_pressure.cc)
    for (const char* f : {"threads", "preset", "reuse_packing", "damping", "contact_damping"})
      k["numerics"].erase(f);
    // given grains: their coordinates, not the name they were read from
    if (!k["params"]["packing"].get<std::string>().empty()) {
      std::string bytes;
      for (const auto* v : {&ep_.given_x, &ep_.given_y, &ep_.given_z, &ep_.given_r})
        bytes.append(reinterpret_cast<const char*>(v->data()), v->size() * sizeof(double));
      k["params"]["packing"] = fnv1a_hex(bytes) + " (" + std::to_string(ep_.given_r.size()) + " grains)";
    }
    return k;
  }

 private:
  std::string settle(RunLoop& loop);
  std::string push(RunLoop& loop);
  std::string push_stepwise(RunLoop& loop, double v, double end);
  // the wall speed factor of the adaptive loading after a chunk whose end left the body with
  // unbalanced-force ratio ub
  void adapt_speed(double ub);
  std::string rebuild_trimmed();
  // Settling's progress [0, 1]: the deposition (stage 0) fills 70% and the equilibrium at 1 g
  // (stage 1, with a trimmed body's second settling) the rest; within a stage, the further of
  // the time against its cap and the unbalanced-force ratio ub against its target crit, on a
  // log scale from 1 (a ratio of 1 is a body in free fall) to crit; never backwards.
  double settle_progress(double time_frac, double ub, double crit) {
    double f_ub = 0;
    if (ub <= crit) f_ub = 1;
    else if (ub < 1 && crit > 0 && crit < 1) f_ub = std::log(ub) / std::log(crit);
    const double g = std::min(1.0, std::max(time_frac, f_ub));
    settle_frac_ = std::max(settle_frac_, settle_stage_ == 0 ? 0.7 * g : 0.7 + 0.3 * g);
    return settle_frac_;
  }
  // K = 2 E_h / (gamma h^2 d50): E_h the horizontal force on the wall of a layer d50 deep
  double K() const {
    return 2.0 * std::abs(S_.state.wall_fx[S_.wall]) / (gamma_ * S_.h * S_.h * S_.layer_depth);
  }
  double u_over_h() const { return std::abs(S_.state.wall_dx[S_.wall]) / S_.h; }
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
  int mode_sign() const { return passive_ ? +1 : -1; }

  json job_, params_, output_;          // the job, its "params" and "output"
  dem::EarthPressureScene S_;
  dem::EarthPressureParams ep_;       // the scene's parameters (rebuilt when trimming)
  double gamma_ = 16750;              // unit weight of the body [N/m^3]
  bool passive_ = true;
  int threads_ = 1;
  double wall_ramp_ = 0;              // params.wall_ramp [-]
  dem::Rect region_;                  // the contact-count region [m]
  json settle_info_ = json::object();
  int settle_stage_ = 0;              // 0 deposition under increased gravity, 1 at 1 g
  double settle_frac_ = 0;            // settling's progress so far (settle_progress)
  // where the settling's stages ended: [{stage, time_s, steps}] (the summary's settle.stages)
  json settle_stages_ = json::array();
  // (time_s: since the settling began; a trim restarts the state's clock, so its mark's time is
  // added after it)
  void mark_stage(const char* name, const dem::State& s, const RunLoop& loop) {
    double t = s.time;
    for (const json& st : settle_stages_)
      if (trimmed_ && st["stage"] == "equilibrium before the trim") t += st["time_s"].get<double>();
    settle_stages_.push_back({{"stage", name}, {"time_s", t}, {"steps", loop.total_steps()}});
  }
  bool trimmed_ = false;
  int64_t removed_ = 0;               // grains removed above h
  std::vector<double> trim_x_, trim_y_, trim_z_, trim_r_;  // grains kept by the trim [m]

  // How the wall is driven (params.loading; docs/physics.md, "Loading"): at constant speed, at a
  // speed set between chunks from the unbalanced-force ratio, or in steps of u/h each held until
  // the body is in equilibrium.
  enum class Loading { kConstant, kAdaptive, kStepwise } loading_ = Loading::kConstant;
  double ub_target_ = 0.01;           // unbalanced-force ratio the loading keeps below [-]
  double min_speed_ = 1.0 / 16;       // adaptive: slowest speed / wall_velocity [-]
  double step_ = 0.001;               // stepwise: u/h per step [-]
  double max_hold_ = 0.02;            // stepwise: longest hold of one step, simulated [s]
  // loading state, kept in a checkpoint
  double speed_ = 1;                  // adaptive: the wall's speed / wall_velocity [-]
  bool holding_ = false;              // stepwise: the wall is held at a step's end
  double hold_from_ = 0;              // stepwise: simulated time the hold began [s]
  int64_t holds_ = 0;                 // stepwise: holds ended
  int64_t holds_capped_ = 0;          // stepwise: holds that ended at max_hold, out of balance
  double hold_time_ = 0;              // stepwise: simulated time spent holding [s]
  double push_from_ = -1;             // simulated time the push began [s]
  double speed_sum_ = 0;              // adaptive: sum over chunks of speed x steps
  int64_t speed_steps_ = 0;
};

std::string EarthPressureDriver::build(const json& job, const PackingAccess& access) {
  job_ = job;
  params_ = job["params"];
  output_ = job["output"];
  const json& p = params_;
  const json& ld = p["loading"];
  const std::string mode = ld["mode"];
  loading_ = mode == "adaptive" ? Loading::kAdaptive
             : mode == "stepwise" ? Loading::kStepwise : Loading::kConstant;
  ub_target_ = ld["unbalanced"];
  min_speed_ = ld["min_speed"];
  step_ = ld["step"];
  max_hold_ = ld["max_hold"];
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
  ep.generation_area_fraction = p["generation_area_fraction"];
  ep.wall_grain_clearance = p["wall_grain_clearance"];
  ep.side_walls_depth = p.value("layer", std::string("planar")) == "walls"
                            ? p.value("layer_depth", 1.5) * ep.d50 : 0.0;
  ep.bottom_grain_diameter = p["bottom_grain_diameter"];
  ep.material = material_from(p["material"]);
  ep.numerics = numerics_from(job["numerics"]);
  gamma_ = p["gamma"];
  passive_ = p.value("mode", std::string("passive")) != "active";
  const std::string packing = p["packing"];
  if (!packing.empty()) {
    Packing pk;
    PackingSource src;
    // which files a job may read: packing_source.h (the CLI reads local paths; the daemon its
    // uploads, earlier jobs' results and its import folder only)
    const std::string err = load_packing(packing, access, &pk, &src);
    if (!err.empty()) return "params.packing: " + err;
    if (src.result_file && ep.side_walls_depth > 0)
      return "params.packing: a result file holds the grains' x and y only; a layer between side "
             "walls needs their z too: give a CSV x,y,z,r";
    ep.given_x = pk.x; ep.given_y = pk.y; ep.given_z = pk.z; ep.given_r = pk.r;
  }
  ep_ = ep;
  const std::string err = dem::build_earth_pressure(ep, &S_);
  if (!err.empty()) return err;
  // contact-count region: a 0.25 h square in the middle of the body (the paper's Fig. 7B zoom)
  region_.x0 = 0.35 * ep.length; region_.x1 = region_.x0 + 0.25 * ep.height;
  region_.y0 = 0.25 * ep.height; region_.y1 = region_.y0 + 0.25 * ep.height;
  return "";
}

std::string EarthPressureDriver::settle(RunLoop& loop) {
  dem::State& s = S_.state;
  const json& p = params_;
  const double tmax = p["settle_max_time"], crit = p["settle_max_unbalanced"];
  const double gfac = p["settle_gravity_factor"], release = p["settle_release_time"];
  // stage 0: deposition under gravity x settle_gravity_factor (time scales as 1/sqrt(g), the
  // packing geometry hardly depends on g for such stiff contacts); stage 1: equilibrium at 1 g.
  // With settle_release_time T > 0, stage 1 takes gravity down from gfac g to g linearly over
  // T: a sudden drop releases the elastic energy of the contacts' extra overlap (gfac - 1) m g /
  // K_n at once, the body rebounds and rings, and the equilibrium at 1 g then takes as long as
  // the deposition (bench/accuracy/settle_alternatives.sh). A release over many of the body's
  // wave transits is quasi-static: a chain of grains carries a wave at about sqrt(K_n / m) d
  // (330 m/s for the paper's E_c and density), 0.6 ms up a 0.2 m body, so T = 10 ms is some 15
  // transits. The same T serves every d50: with K_n = E_c R (eq. 3) that speed does not depend
  // on the grain size.
  dem::Model heavy = S_.settle;
  for (double& g : heavy.gravity) g *= gfac;
  if (gfac == 1.0 && settle_stage_ == 0) settle_stage_ = 1;
  const int gi = S_.settle.numerics.guard_interval;
  if (s.step == 0) dem::choose_time_step(settle_stage_ == 0 ? heavy : S_.settle, s);
  // the release started where the deposition ended (a stage mark, so a resumed run follows it)
  auto released_for = [&] {
    for (const json& st : settle_stages_)
      if (st["stage"] == "deposition") return s.time - st["time_s"].get<double>();
    return 0.0;
  };
  while (true) {
    // (a trim comes after the release: the body it keeps settles at 1 g)
    const double t_rel = settle_stage_ == 1 && release > 0 && !trimmed_ ? released_for() : release;
    if (t_rel < release)  // releasing: the deposition's model under the ramp's gravity
      for (int a = 0; a < 3; ++a)
        heavy.gravity[a] = S_.settle.gravity[a] * (1 + (gfac - 1) * (1 - t_rel / release));
    dem::Model& m = settle_stage_ == 0 || t_rel < release ? heavy : S_.settle;
    std::string err = loop.chunk(m, gi);
    if (!err.empty()) return "settling: " + err;
    if (loop.cancelled()) return "";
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
    // the release runs to its end: neither the equilibrium nor the time cap cuts it short
    const bool released = settle_stage_ == 0 || t_rel >= release;
    const bool eq = s.time > 0.05 && ub < crit && z >= 3.0 && released;
    loop.progress(settle_progress(s.time / tmax, ub, crit));
    loop.checkpoint();
    if (settle_stage_ == 0 && (eq || s.time >= tmax)) {
      settle_stage_ = 1;  // deposited: now find the equilibrium under the real gravity
      mark_stage("deposition", s, loop);
      continue;
    }
    if (!(eq || (s.time >= tmax && released))) continue;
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
      mark_stage("equilibrium before the trim", s, loop);
      removed_ = static_cast<int64_t>(S_.free_grains.size() - trim_r_.size());
      const std::string e = rebuild_trimmed();
      if (!e.empty()) return e;
      heavy = S_.settle;  // the deposition's model, of the grains kept
      dem::choose_time_step(m, s);
      loop.reset_guard();
      continue;
    }
    const double ke = dem::kinetic_energy(m, s);
    mark_stage(trimmed_ ? "equilibrium after the trim" : "equilibrium", s, loop);
    settle_info_ = {{"time_s", fin(s.time)}, {"steps", loop.total_steps()}, {"unbalanced", fin(ub)},
                    {"kinetic_energy_J", fin(ke)}, {"coordination", fin(z)},
                    {"reached_equilibrium", eq}, {"height_m", fin(b.top)}, {"e0_3d", fin(b.e3d)},
                    {"e0_2d", fin(b.e2d)}, {"contacts", s.contacts},
                    {"grains", S_.free_grains.size()}, {"grains_removed_above_h", removed_},
                    {"stages", settle_stages_}};
    return "";
  }
}

std::string EarthPressureDriver::rebuild_trimmed() {
  ep_.given_x = trim_x_; ep_.given_y = trim_y_; ep_.given_z = trim_z_; ep_.given_r = trim_r_;
  const std::string err = dem::build_earth_pressure(ep_, &S_);
  if (!err.empty()) return "trimming: " + err;
  set_threads(threads_);
  return "";
}

std::string EarthPressureDriver::push(RunLoop& loop) {
  dem::State& s = S_.state;
  dem::Model& m = S_.push;
  const json& p = params_;
  const double v = p["wall_velocity"].get<double>() * mode_sign();
  wall_ramp_ = p["wall_ramp"].get<double>();
  const double end = p["u_over_h_end"];
  const double every = output_["series_every"], fevery = output_["frame_every"];
  const int gi = m.numerics.guard_interval;
  FrameBaseline& base = loop.baseline();
  if (base.rot_ref.empty()) {  // start of the push
    base.rot_ref = s.rot_z;
    base.prev_x = s.x; base.prev_y = s.y;
    dem::set_skin(m, s, dem::quasi_static_skin(m));
    dem::choose_time_step(m, s);
    s.wall_vx[S_.wall] = v * ramp(0);
    loop.add_frame_marks(fevery, end);
    loop.record(m);
    loop.take_frame(m);  // frame 0: the settled packing
    // stepwise: one sample at each step's end, in equilibrium
    loop.start_samples(loading_ == Loading::kStepwise ? step_ : every);
    push_from_ = s.time;
  }
  if (loading_ == Loading::kStepwise) return push_stepwise(loop, v, end);
  const bool adaptive = loading_ == Loading::kAdaptive;
  while (u_over_h() < end - 1e-12) {
    // steps to the next sample (series or frame), at most a guard interval
    const double target = std::min(loop.next_mark(), end);
    const double du = (target - u_over_h()) * S_.h;
    const double vs = adaptive ? v * speed_ : v;  // the constant loading: exactly v
    int64_t n = static_cast<int64_t>(std::ceil(du / (std::abs(vs) * s.dt) - 1e-9));
    n = std::max<int64_t>(1, std::min<int64_t>(n, gi));
    loop.advance(m, n, [&](dem::State& st) { st.wall_vx[S_.wall] = vs * ramp(u_over_h()); });
    if (adaptive) {
      speed_sum_ += speed_ * static_cast<double>(n);
      speed_steps_ += n;
      adapt_speed(dem::unbalanced_force(m, s));
    }
    const bool guard_now = s.step % gi < n;
    if (guard_now) {
      std::string err = loop.check_guard(m);
      if (!err.empty()) return "push: " + err;
    }
    loop.observe(m, u_over_h(), every, 1e-12, 1e-9);
    if (guard_now) {
      if (loop.cancelled()) return "";
      loop.progress(u_over_h() / end);
      loop.checkpoint();
    }
  }
  s.wall_vx[S_.wall] = 0;
  return "";
}

// Adaptive loading: a multiplicative controller on the wall speed. The unbalanced-force ratio
// (YADE's unbalancedForce: mean resultant force on the free grains over the mean contact force)
// measures how far the body is from static equilibrium; where it exceeds the target the body is
// flowing faster than it can carry the load quasi-statically (the shear zones forming), and the
// wall slows by 20% per chunk; where it is below half the target (the elastic part, or a steady
// residual state) the wall speeds up by 10% per chunk, to params.wall_velocity at most and to
// min_speed x that at least.
void EarthPressureDriver::adapt_speed(double ub) {
  if (!std::isfinite(ub) || ub > ub_target_) {
    speed_ = std::max(min_speed_, speed_ * 0.8);
  } else if (ub < 0.5 * ub_target_) {
    speed_ = std::min(1.0, speed_ * 1.1);
  }
}

// Stepwise loading: the wall advances by step x h at params.wall_velocity, then stands while
// the body relaxes (Cundall damping removes the kinetic energy) until the unbalanced-force ratio
// falls below the target or max_hold passes; K is sampled there, at (or near) equilibrium, as a
// strain-controlled quasi-static test samples its stress. Frames are taken at the holds' ends.
std::string EarthPressureDriver::push_stepwise(RunLoop& loop, double v, double end) {
  dem::State& s = S_.state;
  dem::Model& m = S_.push;
  const int gi = m.numerics.guard_interval;
  const double tol = 1e-9;
  auto after_chunk = [&](int64_t n) -> std::string {
    const bool guard_now = s.step % gi < n;
    if (guard_now) {
      std::string err = loop.check_guard(m);
      if (!err.empty()) return "push: " + err;
      loop.progress(u_over_h() / end);
      loop.checkpoint();
    }
    return "";
  };
  while (u_over_h() < end - 1e-12) {
    if (!holding_) {
      // the next stop: the next multiple of the step, or the end
      const double stop = std::min(end, (std::floor(u_over_h() / step_ + tol) + 1) * step_);
      while (u_over_h() < stop - 1e-12) {
        const double du = (stop - u_over_h()) * S_.h;
        int64_t n = static_cast<int64_t>(std::ceil(du / (std::abs(v) * s.dt) - 1e-9));
        n = std::max<int64_t>(1, std::min<int64_t>(n, gi));
        loop.advance(m, n, [&](dem::State& st) { st.wall_vx[S_.wall] = v * ramp(u_over_h()); });
        std::string err = after_chunk(n);
        if (!err.empty()) return err;
        if (loop.cancelled()) return "";
      }
      s.wall_vx[S_.wall] = 0;
      holding_ = true;
      hold_from_ = s.time;
    }
    // hold: the wall stands until the body is in equilibrium
    double ub = dem::unbalanced_force(m, s);
    while (ub >= ub_target_ && s.time - hold_from_ < max_hold_) {
      loop.advance(m, gi, [&](dem::State& st) { st.wall_vx[S_.wall] = 0; });
      std::string err = after_chunk(gi);
      if (!err.empty()) return err;
      if (loop.cancelled()) return "";
      ub = dem::unbalanced_force(m, s);
    }
    holds_capped_ += ub >= ub_target_;
    ++holds_;
    hold_time_ += s.time - hold_from_;
    holding_ = false;
    loop.observe(m, u_over_h(), step_, 1e-9, 1e-9);
  }
  s.wall_vx[S_.wall] = 0;
  return "";
}

void EarthPressureDriver::add_summary(json& sum, const Series& series,
                                      const json& frame_index) const {
  const auto& uh = *series.column("u_over_h");
  const auto& Kc = *series.column("K");
  const auto& ct = *series.column("contacts");
  double kmax = 0, ukmax = 0, res_sum = 0;
  int res_n = 0;
  for (std::size_t r = 0; r < uh.size(); ++r) {
    if (Kc[r] > kmax) { kmax = Kc[r]; ukmax = uh[r]; }
    if (uh[r] >= kResidualFrom - 1e-9 && uh[r] <= kResidualTo + 1e-9) { res_sum += Kc[r]; ++res_n; }
  }
  sum["K_max"] = fin(kmax);
  sum["u_over_h_at_K_max"] = fin(ukmax);
  // the benchmark's K_max: K averaged over kKMaxWindow of u/h before its peak (a raw peak is
  // often a spike of the push's first steps), the one the accuracy tables and K_error judge
  const auto [kavg, ukavg] = averaged_peak(uh, Kc);
  // null when the push is shorter than the window
  sum["K_max_averaged"] = std::isfinite(kavg) ? json(kavg) : json(nullptr);
  sum["u_over_h_at_K_max_averaged"] = std::isfinite(ukavg) ? json(ukavg) : json(nullptr);
  // what is known of K's error: the bias of the wall speed, the scatter between packings
  sum["K_error"] = k_error(job_, kavg, res_n > 0 ? res_sum / res_n : std::nan(""));
  if (res_n > 0) {
    sum["K_residual"] = fin(res_sum / res_n);
  } else {
    // no sample in the residual window: no residual value, and why
    char reason[160];
    std::snprintf(reason, sizeof reason,
                  "no sample in the residual window u/h %.2f-%.2f: the push ended at u/h = %.4g",
                  kResidualFrom, kResidualTo, uh.empty() ? 0.0 : uh.back());
    sum["K_residual"] = nullptr;
    sum["K_residual_reason"] = reason;
  }
  sum["contacts_start"] = ct.empty() ? 0.0 : ct.front();
  sum["contacts_end"] = ct.empty() ? 0.0 : ct.back();
  sum["settle"] = settle_info_;
  sum["e0"] = settle_info_.value("e0_3d", 0.0);
  sum["e0_definition"] = "e = (body area x layer depth d50 - grain volume) / grain volume";
  // inertial number I = gamma_dot d50 sqrt(rho / p) (rho the inertial density, x mass_scaling)
  // with gamma_dot = v / h and p the mean geostatic pressure gamma h / 2 (GDR MiDi 2004)
  // with the mean wall speed of the push (the loading may vary it)
  const double push_time = push_from_ >= 0 ? S_.state.time - push_from_ : 0;
  const double u_end = uh.empty() ? 0.0 : uh.back() * S_.h;
  const double v_mean = loading_ == Loading::kConstant || !(push_time > 0)
                            ? params_["wall_velocity"].get<double>() : u_end / push_time;
  json ld = {{"mode", loading_ == Loading::kConstant ? "constant"
                      : loading_ == Loading::kAdaptive ? "adaptive" : "stepwise"},
             {"mean_wall_velocity_m_s", fin(v_mean)}, {"push_time_s", fin(push_time)}};
  if (loading_ == Loading::kAdaptive)
    ld["mean_speed_ratio"] = fin(speed_steps_ > 0 ? speed_sum_ / static_cast<double>(speed_steps_) : 1.0);
  if (loading_ == Loading::kStepwise) {
    ld["holds"] = holds_;
    ld["holds_out_of_balance"] = holds_capped_;
    ld["hold_time_s"] = fin(hold_time_);
  }
  sum["loading"] = ld;
  const double pr = gamma_ * S_.h / 2;
  sum["inertial_number"] = fin(v_mean / S_.h * S_.d50 *
                               std::sqrt(S_.push.material.density * S_.push.numerics.mass_scaling / pr));
  if (!frame_index.empty()) sum["shear_final"] = frame_index.back()["shear"];
}

void EarthPressureDriver::save(json& meta) const {
  meta["settle"] = settle_info_;
  meta["settle_stage"] = settle_stage_;
  meta["settle_stages"] = settle_stages_;
  meta["trimmed"] = trimmed_;
  meta["removed"] = removed_;
  meta["trim_x"] = trim_x_;
  meta["trim_y"] = trim_y_;
  meta["trim_z"] = trim_z_;
  meta["trim_r"] = trim_r_;
  meta["loading"] = {{"speed", speed_}, {"holding", holding_}, {"hold_from", hold_from_},
                     {"holds", holds_}, {"holds_capped", holds_capped_}, {"hold_time", hold_time_},
                     {"push_from", push_from_}, {"speed_sum", speed_sum_},
                     {"speed_steps", speed_steps_}};
}

bool EarthPressureDriver::restore(const json& meta) {
  settle_stage_ = meta.value("settle_stage", 0);
  settle_stages_ = meta.value("settle_stages", json::array());
  if (meta.contains("loading")) {
    const json& l = meta.at("loading");
    speed_ = l.at("speed");
    holding_ = l.at("holding");
    hold_from_ = l.at("hold_from");
    holds_ = l.at("holds");
    holds_capped_ = l.at("holds_capped");
    hold_time_ = l.at("hold_time");
    push_from_ = l.at("push_from");
    speed_sum_ = l.at("speed_sum");
    speed_steps_ = l.at("speed_steps");
  }
  settle_info_ = meta.value("settle", json::object());
  if (meta.value("trimmed", false)) {  // the run had removed grains above h: rebuild that scene
    trimmed_ = true;
    removed_ = meta.at("removed");
    trim_x_ = meta.at("trim_x").get<std::vector<double>>();
    trim_y_ = meta.at("trim_y").get<std::vector<double>>();
    trim_z_ = meta.value("trim_z", std::vector<double>{});
    trim_r_ = meta.at("trim_r").get<std::vector<double>>();
    if (trim_z_.size() != trim_r_.size() || !rebuild_trimmed().empty()) return false;
  }
  return true;
}

}  // namespace

std::unique_ptr<SceneDriver> make_earth_pressure_driver() {
  return std::make_unique<EarthPressureDriver>();
}

}  // namespace api
