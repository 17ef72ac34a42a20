// scene_box_settle_driver.cc: grains generated in a lidless box settle under gravity for a
// given time (params.duration [s]); one phase, frames and samples by simulated time.
#include <string>

#include "api/run_loop.h"
#include "api/scene_driver.h"
#include "api/scene_params.h"
#include "core/generate.h"

namespace api {
namespace {

using nlohmann::json;

class BoxSettleDriver : public SceneDriver {
 public:
  std::string build(const json& job, const PackingAccess& packing) override;
  dem::State& state() override { return state_; }
  const dem::Model& model() const override { return model_; }
  void set_threads(int threads) override { model_.numerics.threads = threads; }

  const std::vector<Phase>& phases() const override {
    static const std::vector<Phase> kPhases = {{"run", 1.0}};
    return kPhases;
  }
  std::string run_phase(int k, RunLoop& loop) override;

  std::vector<Column> columns() const override { return {}; }
  void sample(std::vector<double>& /*row*/) const override {}
  dem::Rect contact_region() const override { return region_; }

  const std::vector<uint32_t>& free_grains() const override { return grains_; }
  double frame_position() const override { return 0; }
  double layer_depth() const override { return d50_; }
  // no analyses: the grids and shear zones are the earth-pressure body's
  dem::Rect body(const dem::Model& /*m*/) const override { return dem::Rect{}; }
  FrameSettings frame_settings() const override {
    FrameSettings fs;
    fs.d50 = d50_;
    return fs;
  }

 private:
  double series_every_ = 0;  // output.series_every [s]
  dem::Model model_;
  dem::State state_;
  std::vector<uint32_t> grains_;  // every grain
  double d50_ = 0;                // r_min + r_max [m]
  double duration_ = 0;           // params.duration [s]
  dem::Rect region_;              // the box [m]
};

std::string BoxSettleDriver::build(const json& job, const PackingAccess& /*packing*/) {
  const json& p = job["params"];
  series_every_ = job["output"]["series_every"];
  dem::Model m;
  m.material = material_from(p["material"]);
  m.numerics = numerics_from(job["numerics"]);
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
  model_ = m;
  d50_ = gp.r_lo + gp.r_hi;
  dem::init_state(model_, state_);
  state_.x = g.x; state_.y = g.y; state_.z = g.z;
  for (std::size_t i = 0; i < model_.size(); ++i) grains_.push_back(static_cast<uint32_t>(i));
  duration_ = p["duration"].get<double>();
  region_ = dem::Rect{0, 0, bx, by};
  return "";
}

std::string BoxSettleDriver::run_phase(int /*k*/, RunLoop& loop) {
  dem::State& s = state_;
  dem::Model& m = model_;
  const int gi = m.numerics.guard_interval;
  if (s.step == 0) {
    dem::choose_time_step(m, s);
    loop.record(m);
    loop.start_samples(series_every_);
  }
  while (s.time < duration_) {
    std::string err = loop.chunk(m, gi);
    if (!err.empty()) return err;
    if (s.step % (20 * gi) == 0) dem::choose_time_step(m, s);
    loop.observe(m, s.time, series_every_, 0, 0);
    if (loop.cancelled()) return "";
    loop.progress(s.time / duration_);
    loop.checkpoint();
  }
  loop.take_frame(m);
  return "";
}

}  // namespace

std::unique_ptr<SceneDriver> make_box_settle_driver() {
  return std::make_unique<BoxSettleDriver>();
}

}  // namespace api
