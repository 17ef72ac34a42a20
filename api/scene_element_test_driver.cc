// scene_element_test_driver.cc: the element tests of the calibration: `triaxial` (spheres in a
// cuboid held by six rigid walls) and `biaxial` (the seed scene's one-grain layer, planar DOF,
// held by four walls in the x-y plane: plane strain). One driver serves both (the layer differs
// only in its walls, its DOF and the layer depth d50 of its stresses and void ratio).
//
// The cell is bounded by rigid walls, as YADE's TriaxialStressController's, and not periodic:
// the engine has plane walls and no periodic cell. The axial direction is y.
//
// Phases: "compact": grains generated loose (solid fraction params.initial_fraction) are
// compacted isotropically to sigma_3 by every wall's servo (element_test.h), with the
// inter-particle friction params.compaction_friction_deg (0: dense; the material's mu: loose,
// the usual control of the density, e.g. Thornton 2000) and no contact moments; it ends when every wall's stress lies
// within params.stress_tolerance of sigma_3 and the unbalanced-force ratio is below
// params.compaction_unbalanced, or fails at params.compaction_max_time. "shear": the top and
// bottom walls move into the sample at constant speed (axial strain rate params.strain_rate
// referred to the height at the start of the shear) while the lateral walls keep sigma_3 by
// their servo, up to params.axial_strain_end; a lateral stress that stays outside
// params.servo_hold_tolerance over an axial strain of params.servo_hold_strain stops the job.
// Gravity is off.
#include <algorithm>
#include <cmath>
#include <string>

#include "api/element_test.h"
#include "api/run_loop.h"
#include "api/run_support.h"
#include "api/scene_driver.h"
#include "api/scene_params.h"
#include "api/series.h"
#include "core/generate.h"
#include "core/neighbor_list.h"

namespace api {
namespace {

using nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
// walls: 2a the low and 2a+1 the high wall of axis a (x, y = axial, z)
const char* const kWallNames[6] = {"left", "right", "bottom", "top", "back", "front"};

class ElementTestDriver : public SceneDriver {
 public:
  explicit ElementTestDriver(bool planar) : planar_(planar) {}
  std::string build(const json& job, const PackingAccess& packing) override;
  dem::State& state() override { return state_; }
  const dem::Model& model() const override { return shear_; }
  void set_threads(int threads) override {
    compact_.numerics.threads = shear_.numerics.threads = threads;
  }

  const std::vector<Phase>& phases() const override {
    static const std::vector<Phase> kPhases = {{"compact", 0.3}, {"shear", 0.7}};
    return kPhases;
  }
  std::string run_phase(int k, RunLoop& loop) override {
    return k == 0 ? compact(loop) : shear(loop);
  }

  std::vector<Column> columns() const override {
    return {{"axial_strain", "-"}, {"volumetric_strain", "-"}, {"sigma_1", "Pa"},
            {"sigma_2", "Pa"},     {"sigma_3", "Pa"},           {"p", "Pa"},
            {"q", "Pa"},           {"stress_ratio", "-"},       {"void_ratio", "-"},
            {"coordination", "-"}, {"inertial_number", "-"}};
  }
  void sample(std::vector<double>& row) const override;
  dem::Rect contact_region() const override {
    return dem::Rect{pos(0) - d50_, pos(2) - d50_, pos(1) + d50_, pos(3) + d50_};
  }
  void add_progress(json& p) const override {
    p["axial_strain"] = fin(axial_strain());
    p["sigma_1"] = fin(sigma_axis(1));
    p["sigma_3"] = fin(sigma_axis(0));
  }

  const std::vector<uint32_t>& free_grains() const override { return grains_; }
  double frame_position() const override { return axial_strain(); }
  double layer_depth() const override { return d50_; }
  dem::Rect body(const dem::Model& /*m*/) const override { return dem::Rect{}; }  // no analyses
  FrameSettings frame_settings() const override {
    FrameSettings fs;
    fs.d50 = d50_;
    return fs;
  }

  void add_summary(json& sum, const Series& series, const json& frame_index) const override;
  void save(json& meta) const override {
    meta["element"] = {{"sheared", sheared_}, {"h0", h0_}, {"v0", v0_}, {"e0", e0_},
                       {"hold_since", hold_.since()}, {"compaction", compaction_},
                       {"bias", bias_}};
  }
  bool restore(const json& meta) override {
    if (!meta.contains("element")) return false;
    const json& e = meta["element"];
    sheared_ = e.at("sheared");
    h0_ = e.at("h0");
    v0_ = e.at("v0");
    e0_ = e.at("e0");
    hold_.set_since(e.at("hold_since"));
    compaction_ = e.at("compaction");
    bias_ = e.at("bias").get<std::vector<double>>();
    return true;
  }

 private:
  std::string compact(RunLoop& loop);
  std::string shear(RunLoop& loop);
  // the servo of wall w towards sigma_3 in the step about to run
  void servo(dem::State& s, int w, const std::vector<double>& k_wall);
  // adds the walls' work of the step about to run, dt sum |F.v| [J], to wall_work_
  void add_wall_work(const dem::State& s) {
    for (std::size_t w = 0; w < shear_.walls.size(); ++w)
      wall_work_ += s.dt * std::abs(s.wall_fx[w] * s.wall_vx[w] + s.wall_fy[w] * s.wall_vy[w] +
                                    s.wall_fz[w] * s.wall_vz[w]);
  }
  // n steps with the hook, and the stability guard told of the walls' work in them
  std::string advance(RunLoop& loop, dem::Model& m, int n, const dem::StepHook& hook) {
    wall_work_ = 0;
    loop.advance(m, n, hook);
    loop.add_source_work(wall_work_);
    return loop.check_guard(m);
  }

  int axes() const { return cell_.axes; }
  double pos(int w) const { return cell_.pos(state_, w); }
  double len(int a) const { return cell_.len(state_, a); }
  double volume() const { return cell_.volume(state_); }
  double area(int a) const { return cell_.area(state_, a); }
  double sigma_wall(int w) const { return cell_.sigma(state_, w); }
  double sigma_axis(int a) const { return cell_.sigma_axis(state_, a); }
  // the minor stress: the lateral stress, a triaxial's the mean of its two [Pa]
  double sigma_lateral() const {
    return planar_ ? sigma_axis(0) : 0.5 * (sigma_axis(0) + sigma_axis(2));
  }
  double axial_strain() const { return sheared_ ? (h0_ - len(1)) / h0_ : 0.0; }
  double volumetric_strain() const { return sheared_ ? (v0_ - volume()) / v0_ : 0.0; }
  double void_ratio() const { return volume() / solids_ - 1; }
  // the largest relative stress error of the walls (all, or the lateral ones only)
  double stress_error(bool lateral_only, int* worst = nullptr) const;

  bool planar_;
  WallCell cell_;  // the walls of shear_
  dem::Model compact_, shear_;  // the same grains and walls; friction while compacting / mu
  dem::State state_;
  std::vector<uint32_t> grains_;
  double d50_ = 0, solids_ = 0;  // [m], the grains' volume [m^3]
  double sigma3_ = 0, rate_ = 0, eps_end_ = 0, tol_ = 0, unbalanced_ = 0, max_time_ = 0;
  double alpha_ = 0, compact_rate_ = 0, servo_rate_ = 0, series_every_ = 0, frame_every_ = 0;
  double rho_eff_ = 0;  // density x mass scaling [kg/m^3]
  double mu_deg_ = 0;
  HoldMonitor hold_{0.1, 0.01};
  // the shear's state: started, the height and volume at its start [m, m^3], e after compaction
  bool sheared_ = false;
  double h0_ = 0, v0_ = 0, e0_ = 0;
  json compaction_ = json::object();
  double wall_work_ = 0;  // the walls' work in the steps of the running chunk [J]
  double integral_steps_ = 0;                 // params.servo_integral_steps
  std::vector<double> bias_ = std::vector<double>(6, 0.0);  // each wall's integral part [m/s]
};

std::string ElementTestDriver::build(const json& job, const PackingAccess& /*packing*/) {
  const json& p = job["params"];
  series_every_ = job["output"]["series_every"];
  frame_every_ = job["output"]["frame_every"];
  d50_ = p["d50"];
  cell_.m = &shear_;
  cell_.axes = planar_ ? 2 : 3;
  cell_.depth = d50_;
  sigma3_ = p["sigma_3"];
  rate_ = p["strain_rate"];
  eps_end_ = p["axial_strain_end"];
  tol_ = p["stress_tolerance"];
  unbalanced_ = p["compaction_unbalanced"];
  max_time_ = p["compaction_max_time"];
  alpha_ = p["servo_gain"];
  compact_rate_ = p["compaction_rate"];
  servo_rate_ = p["servo_max_rate"];
  integral_steps_ = p["servo_integral_steps"];
  hold_ = HoldMonitor(p["servo_hold_tolerance"].get<double>(), p["servo_hold_strain"].get<double>());
  dem::Model m;
  m.material = material_from(p["material"]);
  m.numerics = numerics_from(job["numerics"]);
  mu_deg_ = m.material.friction_deg;
  rho_eff_ = m.material.density * m.numerics.mass_scaling;
  m.gravity[0] = m.gravity[1] = m.gravity[2] = 0;
  // the generation box: the grains' expected volume (diameters uniform in [0.5, 1.5] d50, as
  // earth_pressure's: E[D^3] = 1.25 d50^3, E[D^2] = 13/12 d50^2) over the initial fraction, of
  // width W and height aspect W (a cube of side W in 3D; the layer d50 deep)
  const std::size_t count = p["count"].get<std::size_t>();
  const double frac = p["initial_fraction"], aspect = p["aspect"];
  double W;
  if (planar_) W = std::sqrt(count * kPi / 4 * 13.0 / 12 * d50_ * d50_ / frac / aspect);
  else W = std::cbrt(count * kPi / 6 * 1.25 * d50_ * d50_ * d50_ / frac / aspect);
  const double H = aspect * W;
  dem::GenerateParams gp;
  gp.count = count;
  gp.r_lo = 0.25 * d50_;
  gp.r_hi = 0.75 * d50_;
  gp.lo[0] = 0; gp.hi[0] = W; gp.lo[1] = 0; gp.hi[1] = H;
  gp.lo[2] = planar_ ? -gp.r_hi : 0; gp.hi[2] = planar_ ? gp.r_hi : W;
  gp.planar = planar_;
  gp.seed = p["seed"].get<uint64_t>();
  dem::Generated g = dem::generate_grains(gp);
  if (!g.error.empty())
    return "the cell cannot take " + std::to_string(count) + " grains at params.initial_fraction " +
           std::to_string(frac) + " (" + g.error + "); lower it";
  solids_ = 0;
  for (double r : g.r) {
    dem::add_sphere(m, r, planar_ ? dem::kDofPlanar : 0);
    solids_ += 4.0 / 3 * kPi * r * r * r;
  }
  const double box[3] = {W, H, W};
  for (int w = 0; w < 2 * axes(); ++w) {
    const int a = w / 2;
    dem::Wall wl;
    wl.name = kWallNames[w];
    for (int k = 0; k < 3; ++k) wl.point[k] = wl.normal[k] = 0;
    wl.point[a] = w % 2 ? box[a] : 0;
    wl.normal[a] = w % 2 ? -1 : 1;
    // frictionless walls: the cell's faces carry normal stress only (principal directions
    // along the axes), as YADE's triaxial cell
    wl.friction_deg = 0;
    m.walls.push_back(wl);
  }
  // the domain: the generation box, with room for a dilating sample
  for (int a = 0; a < 3; ++a) {
    m.domain_lo[a] = -0.5 * box[a];
    m.domain_hi[a] = 1.5 * box[a];
  }
  if (planar_) { m.domain_lo[2] = -gp.r_hi; m.domain_hi[2] = gp.r_hi; }
  shear_ = m;
  compact_ = m;
  compact_.material.friction_deg = p["compaction_friction_deg"];
  // no contact moments while compacting (as earth_pressure's settling): the density is set by
  // the friction alone
  compact_.numerics.rolling = false;
  std::string err = dem::finalize_model(shear_);
  if (err.empty()) err = dem::finalize_model(compact_);
  if (!err.empty()) return err;
  // both phases are quasi-static: the thin skin of earth_pressure's push where the job leaves
  // it to the engine (numerics.skin 0), rather than the engine's 0.3 of the mean radius. The skin
  // changes no result: every pair in contact is listed at any skin
  // (NeighborList.SkinChangesNoResult)
  shear_.numerics.skin = compact_.numerics.skin = dem::quasi_static_skin(shear_);
  dem::init_state(shear_, state_);
  state_.x = g.x; state_.y = g.y; state_.z = g.z;
  grains_.clear();
  for (std::size_t i = 0; i < shear_.size(); ++i) grains_.push_back(static_cast<uint32_t>(i));
  return "";
}

void ElementTestDriver::servo(dem::State& s, int w, const std::vector<double>& k_wall) {
  const int a = w / 2;
  // the speed cap: the cell's strain rate cap over half its extent (both walls of an axis move)
  const double cap = (sheared_ ? servo_rate_ : compact_rate_) * 0.5 * len(a);
  double v = servo_speed(sigma_wall(w), sigma3_, area(a), k_wall[w], s.dt, alpha_, cap);
  // the shear's lateral walls keep moving: a PI servo (servo_pi_speed)
  if (sheared_) v = servo_pi_speed(v, bias_[w], cap, integral_steps_);
  const double vn = v * shear_.walls[w].normal[a];
  (a == 0 ? s.wall_vx : a == 1 ? s.wall_vy : s.wall_vz)[w] = vn;
}

double ElementTestDriver::stress_error(bool lateral_only, int* worst) const {
  double e = 0;
  for (int w = 0; w < 2 * axes(); ++w) {
    if (lateral_only && w / 2 == 1) continue;
    const double r = std::abs(sigma_wall(w) - sigma3_) / sigma3_;
    if (!(r <= e)) {
      e = r;
      if (worst) *worst = w;
    }
  }
  return e;
}

std::string ElementTestDriver::compact(RunLoop& loop) {
  dem::State& s = state_;
  const int gi = compact_.numerics.guard_interval;
  if (s.step == 0) dem::choose_time_step(compact_, s);
  std::vector<double> k_wall;
  const dem::StepHook hook = [&](dem::State& st) {
    cell_.stiffness(st, k_wall);
    for (int w = 0; w < 2 * axes(); ++w) servo(st, w, k_wall);
    add_wall_work(st);
  };
  double frac = 0;
  for (;;) {
    std::string err = advance(loop, compact_, gi, hook);
    if (!err.empty()) return err;
    if (s.step % (20 * gi) == 0) dem::choose_time_step(compact_, s);
    const double ub = dem::unbalanced_force(compact_, s), se = stress_error(false);
    if (se < tol_ && ub < unbalanced_) break;
    if (s.time > max_time_) {
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "the compaction did not reach sigma_3 = %g Pa in equilibrium within "
                    "params.compaction_max_time = %g s: the largest wall stress error is %.3g%% "
                    "(tolerance %.3g%%), the unbalanced-force ratio %.3g (below %.3g wanted); "
                    "raise compaction_max_time or compaction_rate, or loosen the tolerances",
                    sigma3_, max_time_, 100 * se, 100 * tol_, ub, unbalanced_);
      return buf;
    }
    if (loop.cancelled()) return "";
    // progress: the further of the time against its cap and the stress error on a log scale
    // from 100% to the tolerance; never backwards
    const double f_se = se <= tol_ ? 1.0 : se >= 1 ? 0.0 : std::log(se) / std::log(tol_);
    frac = std::max(frac, std::min(1.0, std::max(s.time / max_time_, 0.9 * f_se)));
    loop.progress(frac);
    loop.checkpoint();
  }
  e0_ = void_ratio();
  json walls = json::array();  // each wall's position along its axis [m]
  for (int w = 0; w < 2 * axes(); ++w) walls.push_back(pos(w));
  compaction_ = {{"time_s", s.time}, {"steps", s.step},
                 {"unbalanced", dem::unbalanced_force(compact_, s)},
                 {"stress_error", stress_error(false)},
                 {"friction_deg", compact_.material.friction_deg}, {"e0", e0_},
                 {"cell_m", {len(0), len(1), len(2)}},
                 {"walls_m", walls}, {"skin_m", s.skin}};
  return "";
}

std::string ElementTestDriver::shear(RunLoop& loop) {
  dem::State& s = state_;
  dem::Model& m = shear_;
  const int gi = m.numerics.guard_interval;
  if (!sheared_) {
    sheared_ = true;
    h0_ = len(1);
    v0_ = volume();
    loop.add_frame_marks(frame_every_, eps_end_);
    loop.record(m);
    loop.start_samples(series_every_);
    // a frame asked for at axial strain 0 (output.frames_at): the compacted sample itself
    loop.observe(m, 0.0, series_every_, 0, 0);
  }
  // the axial walls at constant speed: each eps_dot h0 / 2 into the sample (Thornton 2000)
  const double v_axial = 0.5 * rate_ * h0_;
  std::vector<double> k_wall;
  const dem::StepHook hook = [&](dem::State& st) {
    cell_.stiffness(st, k_wall);
    for (int w = 0; w < 2 * axes(); ++w) {
      if (w / 2 == 1) st.wall_vy[w] = v_axial * m.walls[w].normal[1];
      else servo(st, w, k_wall);
    }
    add_wall_work(st);
  };
  while (axial_strain() < eps_end_) {
    std::string err = advance(loop, m, gi, hook);
    if (!err.empty()) return err;
    if (s.step % (20 * gi) == 0) dem::choose_time_step(m, s);
    int worst = 0;
    const double se = stress_error(true, &worst);
    err = hold_.observe(axial_strain(), se, kWallNames[worst]);
    if (!err.empty()) return err;
    loop.observe(m, axial_strain(), series_every_, 0, 0);
    if (loop.cancelled()) return "";
    loop.progress(axial_strain() / eps_end_);
    loop.checkpoint();
  }
  loop.record(m);
  loop.take_frame(m);
  return "";
}

void ElementTestDriver::sample(std::vector<double>& row) const {
  const double s1 = sigma_axis(1), s3 = sigma_axis(0), s2 = planar_ ? 0.0 : sigma_axis(2);
  const double lat = sigma_lateral();
  // p: the mean of the test's principal stresses (three; the layer's two in plane), q the
  // deviator sigma_1 - the lateral stress
  const double p = planar_ ? 0.5 * (s1 + s3) : (s1 + s2 + s3) / 3;
  const double q = s1 - lat;
  const double n = static_cast<double>(shear_.size());
  // the inertial number I = eps_dot d50 / sqrt(p / rho) (GDR MiDi 2004, Eur. Phys. J. E 14),
  // with the inertial density of the mass scaling; 0 before the shear
  const double inertial = sheared_ && p > 0 ? rate_ * d50_ / std::sqrt(p / rho_eff_) : 0.0;
  for (double v : {axial_strain(), volumetric_strain(), s1, s2, s3, p, q, p > 0 ? q / p : 0.0,
                   void_ratio(), n > 0 ? 2.0 * state_.contacts / n : 0.0, inertial})
    row.push_back(v);
}

void ElementTestDriver::add_summary(json& sum, const Series& series,
                                    const json& /*frame_index*/) const {
  const std::vector<double>* e1 = series.column("axial_strain");
  const std::vector<double>* ev = series.column("volumetric_strain");
  const std::vector<double>* s1 = series.column("sigma_1");
  const std::vector<double>* s2 = series.column("sigma_2");
  const std::vector<double>* s3 = series.column("sigma_3");
  std::vector<double> lat(s3->size());
  for (std::size_t k = 0; k < lat.size(); ++k)
    lat[k] = planar_ ? (*s3)[k] : 0.5 * ((*s2)[k] + (*s3)[k]);
  // the dilatancy's window: +-1% axial strain about the peak
  json b = element_summary(*e1, *ev, *s1, lat, 0.01, mu_deg_, e0_, void_ratio());
  b["compaction"] = compaction_;
  b["sigma_3_target_Pa"] = sigma3_;
  b["strain_rate_per_s"] = rate_;
  b["test"] = planar_ ? "biaxial (plane strain, one-grain layer)" : "triaxial (six walls)";
  sum["element_test"] = b;
}

}  // namespace

std::unique_ptr<SceneDriver> make_triaxial_driver() {
  return std::make_unique<ElementTestDriver>(false);
}
std::unique_ptr<SceneDriver> make_biaxial_driver() {
  return std::make_unique<ElementTestDriver>(true);
}

}  // namespace api
