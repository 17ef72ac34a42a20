// frame_output.cc: see frame_output.h.
#include "api/frame_output.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "api/file_io.h"
#include "api/json_arrays.h"
#include "api/run_support.h"
#include "api/side_by_side.h"
#include "core/analysis_chains.h"
#include "core/analysis_shear.h"
#include "core/analysis_vortex.h"
#include "core/analysis_zones.h"
#include "core/scene_earth_pressure.h"

namespace api {
namespace {

using nlohmann::json;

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

json shear_json(const dem::ShearZones& z, double d50) {
  return {{"curved", {{"found", z.curved.found},
                      {"inclination_deg", fin(z.curved.fit_inclination_deg)},
                      {"chord_inclination_deg", fin(z.curved.chord_inclination_deg)},
                      {"thickness_m", fin(z.curved.thickness)},
                      {"thickness_d50", fin(z.curved.thickness / d50)},
                      {"thickness_fwhm_d50", fin(z.curved.thickness_fwhm / d50)},
                      {"profile_peak_deg", fin(z.curved.profile_peak)},
                      {"score_deg", fin(z.curved.score)}}},
          {"radial", {{"found", z.radial.found},
                      {"inclination_to_vertical_deg", fin(z.radial.inclination_to_vertical_deg)}}}};
}

// The zones found wherever they form (core/analysis_zones.h), highest significance first.
json zones_json(const dem::RidgeZones& rz, double d50) {
  json zs = json::array();
  for (const dem::RidgeZone& z : rz.zones) {
    json pts = json::array();
    for (std::size_t k = 0; k < z.x.size(); ++k) pts.push_back({fin(z.x[k]), fin(z.y[k])});
    zs.push_back({{"sign", z.sign},
                  {"start", {fin(z.start_x), fin(z.start_y)}},
                  {"end", {fin(z.end_x), fin(z.end_y)}},
                  {"length_m", fin(z.length)},
                  {"inclination_deg", fin(z.inclination_deg)},
                  {"chord_inclination_deg", fin(z.chord_inclination_deg)},
                  {"thickness_fwhm_m", fin(z.thickness_fwhm)},
                  {"thickness_fwhm_d50", fin(z.thickness_fwhm / d50)},
                  {"thickness_m", fin(z.thickness)},
                  {"thickness_d50", fin(z.thickness / d50)},
                  {"mean_deg", fin(z.mean_deg)},
                  {"peak_deg", fin(z.peak_deg)},
                  {"significance", fin(z.significance)},
                  {"points", pts}});
  }
  return zs;
}

}  // namespace

dem::Frame make_frame(const dem::Model& m, const dem::State& s,
                      const std::vector<uint32_t>& free_grains, int index, double u_over_h,
                      double layer_depth, FrameBaseline& base) {
  dem::Frame f;
  f.index = index;
  f.step = s.step;
  f.time = s.time;
  f.u_over_h = u_over_h;
  f.layer_depth = layer_depth;
  std::vector<int32_t> pos(m.size(), -1);
  for (std::size_t k = 0; k < free_grains.size(); ++k) {
    const uint32_t i = free_grains[k];
    pos[i] = static_cast<int32_t>(k);
    f.id.push_back(i);
    f.x.push_back(s.x[i]); f.y.push_back(s.y[i]); f.r.push_back(m.radius[i]);
    if (!m.planar) f.z.push_back(s.z[i]);
    f.vx.push_back(s.vx[i]); f.vy.push_back(s.vy[i]);
    // paper: positive = clockwise, i.e. negative rotation about +z (x right, y up)
    const double ref = base.rot_ref.empty() ? 0.0 : base.rot_ref[i];
    f.omega_deg.push_back(dem::paper_rotation_deg(s.rot_z[i] - ref));
    f.dx.push_back(base.prev_x.empty() ? 0.0 : s.x[i] - base.prev_x[i]);
    f.dy.push_back(base.prev_y.empty() ? 0.0 : s.y[i] - base.prev_y[i]);
  }
  const dem::PairList& P = s.pairs;
  for (std::size_t k = 0; k < P.size(); ++k) {
    if (P.fn[k] <= 0) continue;
    const int32_t a = pos[P.i[k]], b = pos[P.j[k]];
    if (a < 0 || b < 0) continue;
    f.ci.push_back(a); f.cj.push_back(b);
    f.fn.push_back(P.fn[k]); f.fx.push_back(P.f_x[k]); f.fy.push_back(P.f_y[k]);
  }
  base.prev_x = s.x;
  base.prev_y = s.y;
  return f;
}

Analysis analyse_frame(const dem::Frame& f, const dem::Rect& body, const FrameSettings& fs) {
  Analysis a;
  const double d50 = fs.d50;
  dem::WindowSpec spec{body, fs.window * d50, fs.stride * d50};
  if (f.size() == 0 || !(body.x1 - body.x0 > spec.size) || !(body.y1 - body.y0 > spec.size)) return a;
  dem::ShearZoneParams sp;
  sp.wall_x = body.x0;
  sp.bottom_y = body.y0;
  sp.wall_top_y = fs.wall_top;
  sp.curved_sense = fs.curved_sense;  // passive: the wedge rises, its zone turns clockwise
  dem::VortexParams vp;
  vp.bounds = body;
  vp.d50 = d50;
  dem::ShearZones z;
  dem::RidgeZones rz;
  dem::ForceChains chains;
  dem::VortexField vf;
  // the analyses are independent of each other: on the job's threads (the engine's, idle while
  // a frame is taken) they run side by side, each as it would alone, so the result is the same
  side_by_side(fs.threads, {[&] { a.e = dem::void_ratio_grid(f, spec); },
                            [&] {
                              a.w = dem::rotation_grid(f, spec);
                              z = dem::find_shear_zones(a.w, sp);
                              rz = dem::find_ridge_zones(a.w);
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
  a.shear = shear_json(z, d50);
  a.shear["grains_in_shear"] = dem::count_in_shear(f, 5.0);
  a.shear["zones"] = zones_json(rz, d50);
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
  if (p.contains("z")) p["z"].get_to(f->z);
  c["i"].get_to(f->ci); c["j"].get_to(f->cj); c["fn"].get_to(f->fn);
  c["fx"].get_to(f->fx); c["fy"].get_to(f->fy);
  return true;
}

void FrameOutput::post(std::shared_ptr<dem::Frame> f, const dem::Rect& body,
                       const FrameSettings& fs, std::shared_ptr<std::string> series) {
  output_.post([this, f, body, fs, series] { write(*f, body, fs, *series); });
}

void FrameOutput::write_here(dem::Frame& f, const dem::Rect& body, const FrameSettings& fs,
                             const std::string& series) {
  output_.drain();  // the frames before it first
  write(f, body, fs, series);
  deliver();
}

void FrameOutput::deliver() {
  std::vector<json> ready;
  {
    std::lock_guard<std::mutex> lock(written_mu_);
    ready.swap(written_);
  }
  if (on_frame_)
    for (const json& e : ready) on_frame_(e);
}

void FrameOutput::finish() {
  output_.drain();
  deliver();
}

void FrameOutput::sync() {
  if (!unsynced_) return;
  sync_file_system(out_dir_);
  unsynced_ = false;
}

void FrameOutput::write(dem::Frame& f, const dem::Rect& body, const FrameSettings& fs,
                        const std::string& series) {
  computing_ = fs.beside;  // cleared before the sync, and by an exception
  struct Done {
    std::atomic<bool>& flag;
    ~Done() { flag = false; }
  } done{computing_};
  json fields = json::array({"particles", "contacts"});
  const std::string dir = frame_dir(out_dir_, f.index);
  // a frame that cannot be written fails the job (at the run's next post or drain), rather
  // than leaving a hole in its output
  auto write_file = [](const std::string& path, const std::string& data) {
    if (!write_atomic(path, data, false))
      throw OutputError("cannot write " + path + ": " + std::strerror(errno));
  };
  if (!make_dirs(dir)) throw OutputError("cannot create " + dir + ": " + std::strerror(errno));
  // beside the steps on one thread, else on the job's threads (the same result on any count)
  Analysis a = analyse_frame(f, body, fs);
  if (a.grids) {
    write_file(dir + "/void_ratio.json", grid_json(a.e, "-").dump());
    write_file(dir + "/rotation.json", grid_json(a.w, "deg").dump());
    fields.push_back("void_ratio");
    fields.push_back("rotation");
    write_file(dir + "/vortices.json", a.vortices.dump());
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
                              if (!f.z.empty()) pj.add("z", f.z);  // a 3D model's
                            },
                            [&] {
                              cj.add("i", f.ci).add("j", f.cj).add("fn", f.fn).add("fx", f.fx);
                              cj.add("fy", f.fy).add("mean_fn", mean);
                              cj.add("strong", a.extras.contact_strong);
                              cj.add("chain_id", a.extras.chain_id);
                            }});
  write_file(dir + "/particles.json", pj.str());
  write_file(dir + "/contacts.json", cj.str());
  json entry = {{"frame", f.index}, {"u_over_h", fin(f.u_over_h)}, {"step", f.step},
                {"time", fin(f.time)}, {"layer_depth", f.layer_depth}, {"fields", fields},
                {"shear", a.shear}, {"body", {body.x0, body.y0, body.x1, body.y1}}};
  // frames/index.json lists a frame once its files are written
  index_.push_back(entry);
  write_file(out_dir_ + "/frames/index.json", index_.dump());
  write_file(out_dir_ + "/series.json", series);
  unsynced_ = true;
  computing_ = false;  // the sync only waits for the disk
  // beside the steps, synced here (a checkpoint may list the frame once it is written) unless
  // another frame waits, whose sync covers this one's files too (syncfs): a burst of frames does
  // not wait on one sync each. On the run's thread the sync waits for a checkpoint or the
  // summary, one syncfs for them all.
  if (fs.beside && output_.queued() == 0) sync();
  extras_[f.index] = a.extras;  // for the result file, which would otherwise analyse it again
  // and the frame itself while the kept frames stay small (the result file then need not read
  // its JSON files back); beyond kFrameCacheBytes the result file reads them
  constexpr std::size_t kFrameCacheBytes = 64u << 20;
  const std::size_t bytes = 8 * (10 * f.size() + 5 * f.fn.size());
  if (frame_cache_bytes_ + bytes <= kFrameCacheBytes) {
    frame_cache_bytes_ += bytes;
    frames_[f.index] = std::move(f);
  }
  // the frame event goes out from the run's own thread (deliver)
  std::lock_guard<std::mutex> lock(written_mu_);
  written_.push_back(std::move(entry));
}

bool FrameOutput::write_to(ResultWriter& w, const FrameSettings& fs, std::string* err) {
  for (const json& entry : index_) {
    dem::Frame f;
    const std::string dir = frame_dir(out_dir_, entry["frame"]);
    const auto kept = frames_.find(entry["frame"].get<int>());
    if (kept != frames_.end()) {
      f = std::move(kept->second);
    } else if (!load_frame(dir, entry, &f)) {
      *err = "cannot read back frame " + dir;
      return false;
    }
    const auto cached = extras_.find(f.index);
    if (cached != extras_.end()) {
      w.write_frame(f, cached->second);
      continue;
    }
    const json& b = entry["body"];
    const Analysis a = analyse_frame(f, dem::Rect{b[0], b[1], b[2], b[3]}, fs);
    w.write_frame(f, a.extras);
  }
  return true;
}

}  // namespace api
