// stability.cc: the stress suite of the stability guard (core/stability.h) and of validation
// (api/job_schema.h), summarised in docs/stability.md.
//
//   dem_bench_stability           full suite (the table in docs/stability.md)
//   dem_bench_stability --quick   a few seconds (smaller scenes, fewer steps and seeds)
//
// Each case runs the core API directly (Model, add_sphere, finalize_model, init_state, step,
// check_stability every guard_interval steps) and ends in one of:
//   ok        ran all its steps; the final state passes an audit independent of the guard
//   guard     stopped by the guard (the message's kind is shown)
//   rejected  refused before running (finalize_model, generate_grains, validate_job)
//   MISSED    the guard stayed silent but the audit found a non-finite, absurd or blown-up state
// The audit: every value finite, every grain in the domain, overlap <= numerics.max_overlap_ratio
// and, in a closed box, total energy (kinetic + elastic + gravity) not above its start by more
// than 10 % of its scale. Exit status 1 when any case is MISSED.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/generate.h"
#include "core/model.h"
#include "core/simulation.h"
#include "core/stability.h"
#include "core/state.h"
#ifdef DEMD_BENCH_WITH_API
#include "api/job_runner.h"
#include "api/job_schema.h"
#endif

namespace {

using Clock = std::chrono::steady_clock;
bool g_quick = false;

struct Row {
  std::string section, name, outcome, detail;
  long long steps = 0;
  double wall_s = 0;
};
std::vector<Row> g_rows;

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string kind_of(const std::string& err) {
  if (err.find("non-finite") != std::string::npos) return "non-finite";
  if (err.find("left the domain") != std::string::npos) return "left domain";
  if (err.find("overlap") != std::string::npos) return "overlap";
  if (err.find("kinetic energy grew") != std::string::npos) return "energy growth";
  if (err.find("per step") != std::string::npos) return "speed";
  return "other";
}

double total_energy(const dem::Model& m, const dem::State& s) {
  return dem::kinetic_energy(m, s) + dem::elastic_energy(m, s) + dem::gravity_energy(m, s);
}

// Energy scale of a scene: its kinetic + elastic energy plus the gravity energy of a drop
// through the domain height.
double energy_scale(const dem::Model& m, const dem::State& s) {
  double g = std::sqrt(m.gravity[0] * m.gravity[0] + m.gravity[1] * m.gravity[1] + m.gravity[2] * m.gravity[2]);
  double mass = 0;
  for (std::size_t i = 0; i < m.size(); ++i) if (m.inv_mass[i] > 0) mass += m.mass[i];
  return dem::kinetic_energy(m, s) + dem::elastic_energy(m, s) + mass * g * (m.domain_hi[1] - m.domain_lo[1]) + 1e-30;
}

// Audit independent of the guard; "" when sane.
std::string audit(const dem::Model& m, const dem::State& s, double e0, double scale, bool closed) {
  for (std::size_t i = 0; i < m.size(); ++i) {
    const double v[] = {s.x[i], s.y[i], s.z[i], s.vx[i], s.vy[i], s.vz[i], s.wx[i], s.wy[i], s.wz[i]};
    for (double c : v) if (!std::isfinite(c)) return "non-finite value";
    if (s.x[i] < m.domain_lo[0] || s.x[i] > m.domain_hi[0] || s.y[i] < m.domain_lo[1] ||
        s.y[i] > m.domain_hi[1] || s.z[i] < m.domain_lo[2] || s.z[i] > m.domain_hi[2])
      return "grain outside the domain";
  }
  if (!(s.max_overlap_ratio <= m.numerics.max_overlap_ratio)) return "overlap " + fmt("%.3g", s.max_overlap_ratio);
  const double e = total_energy(m, s);
  if (!std::isfinite(e)) return "non-finite energy";
  if (closed && e - e0 > 0.1 * scale) return "energy grew by " + fmt("%.3g", (e - e0) / scale) + " of its scale";
  return "";
}

struct Outcome {
  std::string err;    // guard message
  long long steps = 0;
  std::string audit;  // audit failure when the guard was silent
};

// Runs up to `steps` steps with the guard every guard_interval; audits the end state.
Outcome run(const dem::Model& m, dem::State& s, long long steps, bool closed) {
  const double e0 = total_energy(m, s), scale = energy_scale(m, s);
  dem::GuardState g;
  Outcome o;
  const int gi = m.numerics.guard_interval;
  for (long long k = 0; k < steps; ++k) {
    dem::step(m, s);
    ++o.steps;
    if ((k + 1) % gi == 0 || k + 1 == steps) {
      o.err = dem::check_stability(m, s, g);
      if (!o.err.empty()) return o;
    }
  }
  o.audit = audit(m, s, e0, scale, closed);
  return o;
}

void record(const std::string& section, const std::string& name, const Outcome& o, double wall,
            const std::string& extra) {
  Row r;
  r.section = section;
  r.name = name;
  r.steps = o.steps;
  r.wall_s = wall;
  if (!o.err.empty()) {
    r.outcome = "guard: " + kind_of(o.err);
    r.detail = o.err.substr(0, o.err.find(';'));
    r.steps = o.steps;
  } else if (!o.audit.empty()) {
    r.outcome = "MISSED";
    r.detail = o.audit;
  } else {
    r.outcome = "ok";
  }
  if (!extra.empty()) r.detail = r.detail.empty() ? extra : extra + "; " + r.detail;
  g_rows.push_back(r);
}

void reject(const std::string& section, const std::string& name, const std::string& why) {
  Row r;
  r.section = section;
  r.name = name;
  r.outcome = "rejected";
  r.detail = why.substr(0, 160);
  g_rows.push_back(r);
}

dem::Wall plane(double px, double py, double pz, double nx, double ny, double nz, double fr) {
  dem::Wall w;
  w.point[0] = px; w.point[1] = py; w.point[2] = pz;
  w.normal[0] = nx; w.normal[1] = ny; w.normal[2] = nz;
  w.friction_deg = fr;
  return w;
}

struct BoxSpec {
  std::size_t n = 200;
  double r_lo = 0.0005, r_hi = 0.0015;
  double E = 1e7;
  double damping = 0.08;
  double friction = 18;
  double gravity = 9.81;
  bool rolling = true;
  bool planar = true;
  uint64_t seed = 7;
  double fill = 2.6;  // box side per grain diameter (planar: sqrt n of them)
};

// A walled planar (or 3D) box with grains at random non-overlapping positions. "" or an error.
std::string make_box(const BoxSpec& b, dem::Model& m, dem::State& s) {
  m = dem::Model{};
  m.material.E_c = b.E;
  m.material.friction_deg = b.friction;
  m.numerics.damping = b.damping;
  m.numerics.rolling = b.rolling;
  m.gravity[0] = 0; m.gravity[1] = -b.gravity; m.gravity[2] = 0;
  const double d = b.r_lo + b.r_hi;
  const double w = (b.planar ? std::sqrt(b.n * 1.0) : std::cbrt(b.n * 1.0)) * b.fill * d / 2 + 2 * b.r_hi;
  dem::GenerateParams gp;
  gp.count = b.n; gp.r_lo = b.r_lo; gp.r_hi = b.r_hi; gp.seed = b.seed; gp.planar = b.planar;
  gp.lo[0] = 0; gp.hi[0] = w; gp.lo[1] = 0; gp.hi[1] = 1.4 * w;
  gp.lo[2] = b.planar ? -b.r_hi : 0; gp.hi[2] = b.planar ? b.r_hi : w;
  dem::Generated g = dem::generate_grains(gp);
  if (!g.error.empty()) return g.error;
  for (double r : g.r) dem::add_sphere(m, r, b.planar ? dem::kDofPlanar : 0);
  m.walls.push_back(plane(0, 0, 0, 0, 1, 0, b.friction));
  m.walls.push_back(plane(0, 0, 0, 1, 0, 0, b.friction));
  m.walls.push_back(plane(w, 0, 0, -1, 0, 0, b.friction));
  m.walls.push_back(plane(0, 1.4 * w, 0, 0, -1, 0, b.friction));  // lid: a closed box
  if (!b.planar) {
    m.walls.push_back(plane(0, 0, 0, 0, 0, 1, b.friction));
    m.walls.push_back(plane(0, 0, w, 0, 0, -1, b.friction));
  }
  m.domain_lo[0] = -0.2 * w; m.domain_hi[0] = 1.2 * w;
  m.domain_lo[1] = -0.2 * w; m.domain_hi[1] = 1.6 * w;
  m.domain_lo[2] = b.planar ? -2 * b.r_hi : -0.2 * w; m.domain_hi[2] = b.planar ? 2 * b.r_hi : 1.2 * w;
  const std::string err = dem::finalize_model(m);
  if (!err.empty()) return err;
  dem::init_state(m, s);
  s.x = g.x; s.y = g.y; s.z = g.z;
  return "";
}

double secs(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// 1. The time step swept through the stability limit on a settled dense packing, undamped and
// with the default damping.
void dt_sweep() {
  BoxSpec b;
  b.n = g_quick ? 150 : 400;
  b.E = 1e6;
  b.gravity = 100;  // compacts the box in a few thousand steps
  b.damping = 0.2;
  dem::Model m0;
  dem::State s0;
  if (std::string e = make_box(b, m0, s0); !e.empty()) { reject("dt sweep", "setup", e); return; }
  s0.dt = 0.3 * dem::pwave_dt(m0);
  for (int k = 0; k < 6000; ++k) dem::step(m0, s0);
  m0.gravity[1] = -9.81;
  const double est = dem::stable_dt(m0, s0), pw = dem::pwave_dt(m0);
  const long long steps = g_quick ? 5000 : 50000;
  for (double damping : {0.0, 0.08}) {
    for (double f : {0.1, 0.2, 0.5, 0.8, 1.0, 1.2, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0}) {
      dem::Model m = m0;
      m.numerics.damping = damping;
      dem::State s = s0;
      s.dt = f * est;
      auto t0 = Clock::now();
      Outcome o = run(m, s, steps, true);
      record("dt sweep", "dt = " + fmt("%g", f) + " x stable (" + fmt("%.2f", f * est / pw) +
                             " x P-wave), damping " + fmt("%g", damping),
             o, secs(t0), o.err.empty() && o.audit.empty() ? "max overlap " + fmt("%.2g", s.max_overlap_ratio) + " R" : "");
    }
  }
}

// 2. Extremes.
void extremes() {
  const long long steps = g_quick ? 3000 : 20000;
  {  // radius ratio 1:10
    BoxSpec b;
    b.n = g_quick ? 100 : 300;
    b.r_lo = 0.0002; b.r_hi = 0.002;
    dem::Model m;
    dem::State s;
    if (std::string e = make_box(b, m, s); !e.empty()) reject("extremes", "radius ratio 1:10", e);
    else {
      dem::choose_time_step(m, s);
      auto t0 = Clock::now();
      Outcome o = run(m, s, steps, true);
      record("extremes", "radius ratio 1:10 (0.2-2 mm), settling", o, secs(t0),
             "unbalanced " + fmt("%.2g", dem::unbalanced_force(m, s)));
    }
  }
  for (double E : {1e3, 1e5, 1e7, 1e9, 1e11}) {  // stiffness
    BoxSpec b;
    b.n = g_quick ? 100 : 300;
    b.E = E;
    dem::Model m;
    dem::State s;
    make_box(b, m, s);
    // settle for the same simulated time whatever the stiffness would take 1e7 steps at 1e11;
    // run a fixed step count at dt = 0.5 x estimate instead
    dem::choose_time_step(m, s);
    auto t0 = Clock::now();
    Outcome o = run(m, s, steps, true);
    record("extremes", "E_c = " + fmt("%g", E) + " Pa, settling", o, secs(t0),
           "dt " + fmt("%.2g", s.dt) + " s, max overlap " + fmt("%.2g", s.max_overlap_ratio) + " R");
  }
  for (double ov : {0.1, 0.3, 0.5, 0.7, 0.9}) {  // generated overlapping
    BoxSpec b;
    b.n = 1;
    dem::Model m;
    dem::State s;
    b.gravity = 0;
    make_box(b, m, s);
    // replace the grains by a 6 x 6 square lattice with overlap ov R between neighbours
    dem::Model m2 = m;
    m2.radius.clear(); m2.mass.clear(); m2.inertia.clear(); m2.blocked.clear(); m2.attached_wall.clear();
    const double r = 0.001, pitch = 2 * r - ov * r;
    for (int i = 0; i < 36; ++i) dem::add_sphere(m2, r, dem::kDofPlanar);
    m2.walls.clear();
    for (int k = 0; k < 3; ++k) { m2.domain_lo[k] = -0.05; m2.domain_hi[k] = 0.05; }
    m2.domain_lo[2] = -2 * r; m2.domain_hi[2] = 2 * r;
    dem::finalize_model(m2);
    dem::init_state(m2, s);
    for (int i = 0; i < 36; ++i) { s.x[i] = (i % 6) * pitch; s.y[i] = (i / 6) * pitch; }
    dem::choose_time_step(m2, s);
    auto t0 = Clock::now();
    Outcome o = run(m2, s, steps, false);
    record("extremes", "generated overlapping by " + fmt("%g", ov) + " R (36 grains, lattice)", o, secs(t0),
           o.err.empty() ? "KE after " + fmt("%.2g", dem::kinetic_energy(m2, s)) + " J" : "");
  }
  for (double v0 : {1.0, 10.0, 100.0, 1000.0}) {  // large initial velocities
    BoxSpec b;
    b.n = g_quick ? 100 : 300;
    dem::Model m;
    dem::State s;
    make_box(b, m, s);
    std::mt19937_64 rng(5);
    std::normal_distribution<double> nd(0, v0);
    for (std::size_t i = 0; i < m.size(); ++i) { s.vx[i] = nd(rng); s.vy[i] = nd(rng); }
    dem::choose_time_step(m, s);
    auto t0 = Clock::now();
    Outcome o = run(m, s, steps, true);
    record("extremes", "initial speeds ~" + fmt("%g", v0) + " m/s, walled box", o, secs(t0),
           "dt " + fmt("%.2g", s.dt) + " s");
  }
  {  // resting grains: no drift, no creep
    BoxSpec b;
    b.n = g_quick ? 30 : 60;
    b.E = 1e6;
    b.gravity = 9.81;
    b.damping = 0.3;
    dem::Model m;
    dem::State s;
    make_box(b, m, s);
    dem::choose_time_step(m, s);
    for (int k = 0; k < 60000; ++k) dem::step(m, s);  // settle
    m.numerics.damping = 0.08;
    const std::vector<double> x0 = s.x, y0 = s.y;
    const long long rest = g_quick ? 100000 : 1000000;
    auto t0 = Clock::now();
    Outcome o = run(m, s, rest, true);
    double dmax = 0, vmax = 0;
    for (std::size_t i = 0; i < m.size(); ++i) {
      dmax = std::max(dmax, std::hypot(s.x[i] - x0[i], s.y[i] - y0[i]));
      vmax = std::max(vmax, std::hypot(s.vx[i], s.vy[i]));
    }
    record("extremes", "resting packing, " + std::to_string(m.size()) + " grains, " + std::to_string(rest) + " steps", o,
           secs(t0), "max displacement " + fmt("%.2g", dmax) + " m = " + fmt("%.2g", dmax / m.r_mean) +
                         " r_mean, max speed " + fmt("%.2g", vmax) + " m/s");
  }
  {  // undamped elastic run: energy drift
    BoxSpec b;
    b.n = g_quick ? 50 : 100;
    b.E = 1e6;
    b.gravity = 0;
    b.damping = 0;
    b.friction = 0;
    b.rolling = false;
    b.fill = 4;
    dem::Model m;
    dem::State s;
    make_box(b, m, s);
    std::mt19937_64 rng(9);
    std::normal_distribution<double> nd(0, 0.05);
    for (std::size_t i = 0; i < m.size(); ++i) { s.vx[i] = nd(rng); s.vy[i] = nd(rng); }
    s.dt = 0.1 * dem::pwave_dt(m);
    const long long total = g_quick ? 100000 : 1000000;
    const double e0 = total_energy(m, s);
    double worst = 0;
    dem::GuardState g;
    Outcome o;
    auto t0 = Clock::now();
    for (long long k = 0; k < total; ++k) {
      dem::step(m, s);
      ++o.steps;
      if ((k + 1) % 100 == 0) {
        o.err = dem::check_stability(m, s, g);
        if (!o.err.empty()) break;
        worst = std::max(worst, std::abs(total_energy(m, s) - e0) / e0);
      }
    }
    if (o.err.empty()) o.audit = audit(m, s, e0, e0, true);
    record("extremes", "undamped frictionless elastic gas, " + std::to_string(m.size()) + " grains, " +
                           std::to_string(total) + " steps at 0.1 x P-wave",
           o, secs(t0), "energy drift max " + fmt("%.2g", worst) + " (relative), collisions: " +
                            std::to_string(s.rebuilds) + " list rebuilds");
  }
}

// 3. Randomised scenes (property-based): random counts, radii, stiffness, damping, friction,
// velocities and dt factors.
void random_scenes() {
  const int seeds = g_quick ? 40 : 300;
  std::map<std::string, int> tally;
  double worst_wall = 0;
  long long steps_total = 0;
  std::vector<std::string> missed;
  for (int seed = 1; seed <= seeds; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    BoxSpec b;
    b.n = 1 + static_cast<std::size_t>((g_quick ? 60 : 300) * u(rng));
    b.r_lo = std::pow(10, -4 + 2 * u(rng));
    b.r_hi = b.r_lo * (1 + 9 * u(rng));
    b.E = std::pow(10, 3 + 8 * u(rng));
    b.damping = 0.95 * u(rng);
    b.friction = 60 * u(rng);
    b.rolling = u(rng) < 0.5;
    b.planar = u(rng) < 0.7;
    b.gravity = u(rng) < 0.8 ? 9.81 : 0;
    b.seed = seed;
    b.fill = 2.2 + 2 * u(rng);
    const double v0 = std::pow(10, -3 + 4 * u(rng));
    const double f = std::pow(10, -1 + std::log10(200.0) * u(rng));  // 0.1 .. 20
    dem::Model m;
    dem::State s;
    const std::string e = make_box(b, m, s);
    if (!e.empty()) { ++tally["rejected"]; continue; }
    for (std::size_t i = 0; i < m.size(); ++i) {
      s.vx[i] = v0 * (u(rng) - 0.5); s.vy[i] = v0 * (u(rng) - 0.5);
      if (!b.planar) s.vz[i] = v0 * (u(rng) - 0.5);
    }
    s.dt = f * dem::stable_dt(m, s);
    auto t0 = Clock::now();
    Outcome o = run(m, s, g_quick ? 2000 : 10000, true);
    worst_wall = std::max(worst_wall, secs(t0));
    steps_total += o.steps;
    if (!o.err.empty()) ++tally["guard: " + kind_of(o.err)];
    else if (!o.audit.empty()) {
      ++tally["MISSED"];
      missed.push_back("seed " + std::to_string(seed) + ": " + o.audit + " (n " + std::to_string(m.size()) +
                       ", E_c " + fmt("%.3g", b.E) + ", damping " + fmt("%.2f", b.damping) + ", dt " +
                       fmt("%.3g", f) + " x stable, v0 " + fmt("%.3g", v0) + " m/s, planar " +
                       (b.planar ? "yes" : "no") + ", KE " + fmt("%.3g", dem::kinetic_energy(m, s)) +
                       " J, elastic " + fmt("%.3g", dem::elastic_energy(m, s)) + " J)");
    }
    else ++tally["ok"];
  }
  for (auto& [k, v] : tally) {
    Row r;
    r.section = "random scenes";
    r.name = std::to_string(seeds) + " seeds (n 1-" + (g_quick ? "60" : "300") + ", E_c 1e3-1e11, dt 0.1-20 x stable)";
    r.outcome = k;
    r.detail = std::to_string(v) + " cases";
    g_rows.push_back(r);
  }
  Row r;
  r.section = "random scenes";
  r.name = "all seeds";
  r.outcome = missed.empty() ? "no crash, no hang" : "MISSED";
  r.steps = steps_total;
  r.wall_s = worst_wall;
  r.detail = "slowest case " + fmt("%.2f", worst_wall) + " s";
  for (auto& s : missed) r.detail += "; " + s;
  g_rows.push_back(r);
}

#ifdef DEMD_BENCH_WITH_API
// 4. Whole jobs through validation and api::run_job (box_settle): what the daemon would do.
// Checks that no NaN or Infinity reaches a result file (the JSON files are scanned).
void jobs() {
  using nlohmann::json;
  namespace fs = std::filesystem;
  struct J { const char* name; json job; };
  const std::vector<J> cases = {
      {"default small box (50 grains)", {{"scene", "box_settle"}, {"params", {{"count", 50}, {"duration", 0.02}}}}},
      {"E_c = 1e3 Pa (too soft for its weight)",
       {{"scene", "box_settle"}, {"params", {{"count", 200}, {"duration", 0.2}, {"material", {{"E_c", 1e3}}}}}}},
      {"dt = 1e-3 s (above the estimate)",
       {{"scene", "box_settle"}, {"params", {{"count", 50}}}, {"numerics", {{"dt", 1e-3}}}}},
      {"box narrower than 2 r_max",
       {{"scene", "box_settle"}, {"params", {{"count", 5}, {"box", {0.002, 0.1, 0.05}}}}}},
      {"E_c = 0", {{"scene", "box_settle"}, {"params", {{"material", {{"E_c", 0}}}}}}},
      {"box too full (5000 grains)", {{"scene", "box_settle"}, {"params", {{"count", 5000}, {"duration", 0.01}}}}},
      {"dt at the estimate, undamped",
       {{"scene", "box_settle"}, {"params", {{"count", 200}, {"duration", 0.05}}},
        {"numerics", {{"dt_safety", 1.0}, {"damping", 0.0}}}}},
  };
  for (const auto& c : cases) {
    auto errs = api::validate_job(c.job);
    if (!errs.empty()) {
      reject("jobs (run_job)", c.name, errs[0].pointer + " " + errs[0].message);
      continue;
    }
    const json n = api::normalize_job(c.job);
    fs::path dir = fs::temp_directory_path() / ("dem-bench-stability-" + std::to_string(g_rows.size()));
    fs::remove_all(dir);
    api::RunOptions opt;
    opt.out_dir = dir.string();
    opt.checkpoint_interval_s = 0;
    auto t0 = Clock::now();
    api::RunResult res = api::run_job(n, opt);
    Row r;
    r.section = "jobs (run_job)";
    r.name = c.name;
    r.wall_s = secs(t0);
    r.steps = res.summary.is_object() ? res.summary.value("steps", 0LL) : 0;
    r.outcome = res.status == api::RunResult::Status::kSucceeded ? "ok" : res.error.find("unstable") != std::string::npos ? "guard: " + kind_of(res.error) : "failed";
    r.detail = res.error.substr(0, 160);
    int nan_files = 0, files = 0;
    std::error_code ec;
    for (auto& e : fs::recursive_directory_iterator(dir, ec)) {
      if (!e.is_regular_file() || e.path().extension() != ".json") continue;
      ++files;
      std::ifstream f(e.path());
      std::stringstream ss;
      ss << f.rdbuf();
      const std::string t = ss.str();
      if (t.find("NaN") != std::string::npos || t.find("nan") != std::string::npos ||
          t.find("Infinity") != std::string::npos || json::parse(t, nullptr, false).is_discarded())
        ++nan_files;
    }
    if (nan_files) r.outcome = "MISSED";
    r.detail += (r.detail.empty() ? "" : "; ") + std::to_string(files) + " JSON files, " +
                std::to_string(nan_files) + " with NaN/Infinity or unparsable";
    g_rows.push_back(r);
    fs::remove_all(dir, ec);
  }
}
#endif

std::string md_escape(std::string s) {
  for (std::size_t p = 0; (p = s.find('|', p)) != std::string::npos; p += 2) s.replace(p, 1, "\\|");
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) g_quick = true;
    else { std::fprintf(stderr, "usage: %s [--quick]\n", argv[0]); return 2; }
  }
  auto t0 = Clock::now();
  dt_sweep();
  extremes();
  random_scenes();
#ifdef DEMD_BENCH_WITH_API
  jobs();
#endif
  std::printf("| section | case | steps | outcome | detail |\n| --- | --- | ---: | --- | --- |\n");
  std::map<std::string, int> tally;
  int missed = 0;
  for (const auto& r : g_rows) {
    std::printf("| %s | %s | %lld | %s | %s |\n", r.section.c_str(), md_escape(r.name).c_str(), r.steps,
                r.outcome.c_str(), md_escape(r.detail).c_str());
    if (r.section != "random scenes") ++tally[r.outcome.substr(0, r.outcome.find(':'))];
    missed += r.outcome == "MISSED";
  }
  std::printf("\n%zu table rows; outside the random scenes:", g_rows.size());
  for (auto& [k, v] : tally) std::printf(" %s %d,", k.c_str(), v);
  std::printf(" MISSED %d; %.1f s wall (%s mode)\n", missed, secs(t0), g_quick ? "quick" : "full");
  return missed ? 1 : 0;
}
