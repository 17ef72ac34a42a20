// throughput.cc: particle-steps per second of the engine in the dense phase of a scene.
//
//   dem_bench_throughput scene  [--d50 0.005] [--count N] [--steps S] [--threads 1,2] [--main-only 1]
//       the seed scene: settle, then push the wall; times S push steps per thread count
//       (--main-only 1: skip the forced-3D and no-rolling rows, for profiling; --packing FILE:
//       push the settled free grains of FILE, a result .h5's first frame or a CSV x,y,z,r,
//       instead of settling, e.g. the d50 = 1 mm body of scripts/validation.sh's d1_v01 run;
//       --order morton|shuffle: the free grains renumbered along a Morton curve, or at random;
//       --write-packing OUT: write the scene's grains as "x,y,r,kind" lines and stop)
//   dem_bench_throughput scaling [--n 1000,10000,100000] [--steps S] [--cases layer,box3d]
//       dense lattices held by walls, one-grain layer and 3D box, rolling on and off
//       (--cases box3d: the 3D box only; --write-packing OUT: write the first lattice, its time
//       step, material and walls for bench/liggghts/box3d_throughput.py, and stop;
//       --packing3d FILE: instead of the lattices, the grains and walls of FILE, in the format
//       --write-packing writes, e.g. a compacted triaxial sample from
//       bench/liggghts/triaxial_packing.py: case packing3d)
//   either mode: --orientations 0: the 3D grains' orientations left as they are
//       (Numerics::orientations, as the jobs run; default 1, integrated);
//       --scalar-loops 1 runs the per-pair loops with branches instead of the
//       vectorised passes (the same results to the bit); --clock cpu times the process's CPU
//       time instead of the wall clock (one thread on a shared machine: the time the process
//       ran, not the time it waited for a core; with several threads it counts every thread's)
// Output: one CSV row per measurement on stdout (with a header), progress on stderr. Each
// figure is the median of 3 repeats. Memory per grain counts the model, the state and the lists.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "api/packing_io.h"
#include "core/generate.h"
#include "core/model.h"
#include "core/neighbor_list.h"
#include "core/scene_earth_pressure.h"
#include "core/simulation.h"
#include "core/state.h"

namespace {

using Clock = std::chrono::steady_clock;
bool g_cpu_clock = false;  // --clock cpu

// seconds: the wall clock, or the process's CPU time (--clock cpu)
double now_s() {
  if (g_cpu_clock) return double(std::clock()) / CLOCKS_PER_SEC;
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

// Numerics::orientations where the engine has it (bench/step3d_compare.sh builds this file
// against older engines too)
bool g_orientations = true;  // --orientations
template <class N>
auto set_orientations(N& n, int) -> decltype(n.orientations = true, void()) {
  n.orientations = g_orientations;
}
template <class N>
void set_orientations(N&, long) {}

std::vector<long> parse_list(const std::string& s) {
  std::vector<long> v;
  std::size_t p = 0;
  while (p < s.size()) {
    std::size_t q = s.find(',', p);
    if (q == std::string::npos) q = s.size();
    v.push_back(std::atol(s.substr(p, q - p).c_str()));
    p = q + 1;
  }
  return v;
}

template <class V>
std::size_t bytes(const V& v) { return v.capacity() * sizeof(typename V::value_type); }

std::size_t memory_bytes(const dem::Model& m, const dem::State& s) {
  std::size_t b = 0;
  for (auto* v : {&m.radius, &m.mass, &m.inertia, &m.inv_mass, &m.inv_inertia}) b += bytes(*v);
  b += bytes(m.blocked) + bytes(m.attached_wall);
  for (auto* v : {&s.x, &s.y, &s.z, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz, &s.qw, &s.qx, &s.qy, &s.qz,
                  &s.rot_z, &s.fx, &s.fy, &s.fz, &s.tx, &s.ty, &s.tz, &s.x_ref, &s.y_ref, &s.z_ref})
    b += bytes(*v);
  const dem::PairList& p = s.pairs;
  b += bytes(p.i) + bytes(p.j) + bytes(p.part_grain) + bytes(p.part_pair) + bytes(p.cross_off) + bytes(p.cross) +
       bytes(p.cross_in_off) + bytes(p.cross_in) + bytes(p.in_off) + bytes(p.in_k);
  for (auto* v : {&p.fs_x, &p.fs_y, &p.fs_z, &p.m_x, &p.m_y, &p.m_z, &p.m_tw, &p.n_x, &p.n_y, &p.n_z, &p.kn, &p.inv_rmin, &p.ra, &p.rb,
                  &p.f_x, &p.f_y, &p.f_z, &p.ti_x, &p.ti_y, &p.ti_z, &p.tj_x, &p.tj_y, &p.tj_z, &p.fn})
    b += bytes(*v);
  return b;
}

// Median particle-steps/s of `steps` steps, 3 repeats on copies of the state, and the grain-grain
// contacts per grain at the end of the timed steps (the same in each repeat).
struct Measured {
  double pps = 0;
  double contacts_per_grain = 0;
  std::size_t bytes_per_grain = 0;  // of the stepped state (the 3D pass sizes arrays of its own)
};
Measured measure(const dem::Model& m, const dem::State& s0, long steps) {
  std::vector<double> r;
  Measured out;
  for (int rep = 0; rep < 3; ++rep) {
    dem::State s = s0;
    dem::step(m, s);  // warm the lists
    const double t0 = now_s();
    dem::steps(m, s, steps);  // as the job runner steps (one team of threads for all)
    const double t = now_s() - t0;
    r.push_back(steps * double(m.size()) / t);
    out.contacts_per_grain = double(s.contacts) / double(m.size());
    out.bytes_per_grain = memory_bytes(m, s) / m.size();
  }
  std::sort(r.begin(), r.end());
  out.pps = r[1];
  return out;
}

// A dense static packing of about n equal grains: a square lattice in the layer, a simple cubic
// one in 3D, at a spacing a just under the diameter, so that every neighbour on the lattice
// touches (coordination 4 in the layer, 6 in 3D; 2 and 3 contacts per grain), held between walls
// on every side that overlap the outer grains as much as the grains overlap each other. Each
// grain's contact forces then cancel and nothing moves (no gravity), so the contacts measured
// are those of the whole run (without the walls the lattice flies apart while it is timed: the
// 3D box loses most of its contacts within 200 steps). The grain count is the nearest full
// lattice: sides round(n^(1/2)) or round(n^(1/3)), the last one rounded to fill n.
void dense_packing(std::size_t n, bool planar, dem::Model& m, dem::State& s) {
  const double r = 0.001, a = 2 * r * 0.9995;
  m = dem::Model{};
  m.material.E_c = 0.3e9;
  m.gravity[0] = m.gravity[1] = m.gravity[2] = 0;
  const int dims = planar ? 2 : 3;
  long side[3] = {1, 1, 1};
  side[0] = std::lround(std::pow(double(n), 1.0 / dims));
  if (planar) side[1] = std::max(1L, std::lround(double(n) / side[0]));
  else { side[1] = side[0]; side[2] = std::max(1L, std::lround(double(n) / double(side[0] * side[1]))); }
  const long count = side[0] * side[1] * side[2];
  for (long q = 0; q < count; ++q) dem::add_sphere(m, r, planar ? dem::kDofPlanar : 0);
  // walls: the outer grains' centres lie at 0 and (side - 1) a; a wall at a - r beyond them
  // overlaps them by 2r - a, as each pair on the lattice overlaps
  for (int k = 0; k < dims; ++k) {
    for (int sgn : {1, -1}) {
      dem::Wall w;
      w.name = std::string(sgn > 0 ? "lo" : "hi") + char('x' + k);
      w.normal[0] = w.normal[1] = w.normal[2] = 0;
      w.normal[k] = sgn;
      w.point[k] = sgn > 0 ? -(a - r) : (side[k] - 1) * a + (a - r);
      w.friction_deg = 30;
      m.walls.push_back(w);
    }
    m.domain_lo[k] = -0.01;
    m.domain_hi[k] = side[k] * a + 0.01;
  }
  if (planar) { m.domain_lo[2] = -r; m.domain_hi[2] = r; }
  set_orientations(m.numerics, 0);
  dem::finalize_model(m);
  dem::init_state(m, s);
  std::size_t q = 0;
  for (long l = 0; l < side[2]; ++l)
    for (long j = 0; j < side[1]; ++j)
      for (long i = 0; i < side[0]; ++i, ++q) { s.x[q] = i * a; s.y[q] = j * a; s.z[q] = l * a; }
  dem::choose_time_step(m, s);
  for (int k = 0; k < 10; ++k) dem::step(m, s);
}

// A 3D packing held by walls, from FILE in the format of --write-packing: "# key value" lines
// (dt [s], E_c [Pa], nu_c, friction_deg, density [kg/m^3], skin [m]; beta, eta if given),
// "# wall nx ny nz px py pz friction_deg" lines, then "x,y,z,r" lines [m]. No gravity: the
// grains rest between the walls as they were written (a sample in equilibrium stays so).
// Returns false with a message on stderr for a file it cannot read.
bool packing3d(const std::string& path, dem::Model& m, dem::State& s) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (!f) { std::fprintf(stderr, "--packing3d: cannot read %s\n", path.c_str()); return false; }
  m = dem::Model{};
  m.gravity[0] = m.gravity[1] = m.gravity[2] = 0;
  std::vector<double> x, y, z;
  double dt = 0, skin = 0;
  char line[512];
  while (std::fgets(line, sizeof line, f)) {
    char key[64];
    double v[7];
    if (line[0] == '#') {
      if (std::sscanf(line, "# wall %lf %lf %lf %lf %lf %lf %lf", &v[0], &v[1], &v[2], &v[3], &v[4],
                      &v[5], &v[6]) == 7) {
        dem::Wall w;
        w.name = "wall" + std::to_string(m.walls.size());
        for (int k = 0; k < 3; ++k) { w.normal[k] = v[k]; w.point[k] = v[3 + k]; }
        w.friction_deg = v[6];
        m.walls.push_back(w);
      } else if (std::sscanf(line, "# %63s %lf", key, &v[0]) == 2) {
        const std::string k = key;
        if (k == "dt") dt = v[0];
        else if (k == "E_c") m.material.E_c = v[0];
        else if (k == "nu_c") m.material.nu_c = v[0];
        else if (k == "friction_deg") m.material.friction_deg = v[0];
        else if (k == "density") m.material.density = v[0];
        else if (k == "beta") m.material.beta = v[0];
        else if (k == "eta") m.material.eta = v[0];
        else if (k == "skin") skin = v[0];
      }
      continue;
    }
    if (std::sscanf(line, "%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3]) != 4) continue;
    x.push_back(v[0]); y.push_back(v[1]); z.push_back(v[2]);
    dem::add_sphere(m, v[3], 0);
  }
  std::fclose(f);
  if (x.empty() || m.walls.empty() || !(dt > 0)) {
    std::fprintf(stderr, "--packing3d: %s has no grains, no walls or no dt\n", path.c_str());
    return false;
  }
  double lo[3] = {x[0], y[0], z[0]}, hi[3] = {x[0], y[0], z[0]};
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double c[3] = {x[i], y[i], z[i]};
    for (int k = 0; k < 3; ++k) { lo[k] = std::min(lo[k], c[k]); hi[k] = std::max(hi[k], c[k]); }
  }
  for (int k = 0; k < 3; ++k) {
    const double pad = 0.5 * (hi[k] - lo[k]) + 0.01;
    m.domain_lo[k] = lo[k] - pad;
    m.domain_hi[k] = hi[k] + pad;
  }
  set_orientations(m.numerics, 0);
  const std::string err = dem::finalize_model(m);
  if (!err.empty()) {
    std::fprintf(stderr, "--packing3d: %s: %s\n", path.c_str(), err.c_str());
    return false;
  }
  dem::init_state(m, s);
  s.x = x; s.y = y; s.z = z;
  s.dt = dt;
  m.numerics.dt = dt;
  if (skin > 0) dem::set_skin(m, s, skin);
  for (int k = 0; k < 10; ++k) dem::step(m, s);
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode = argc > 1 ? argv[1] : "scene";
  double d50 = 0.005;
  long count = 0, steps = 2000;
  double skin = 0;
  bool pwave = false;  // dt = 0.5 x P-wave estimate (YADE's rule in bench/yade/compare.sh)
  bool main_only = false;
  std::string packing;  // --packing: a settled packing (api/packing_io.h) instead of the cache
  std::string write_packing;  // --write-packing: write the scene's grains (x,y,r,kind) and stop
  std::string order = "as-is";  // --order: the free grains' order (as-is, morton, shuffle)
  std::vector<long> threads = {1, 2}, ns = {1000, 10000, 100000};
  std::string cases = "layer,box3d";  // --cases (scaling)
  std::string packing3d_file;  // --packing3d (scaling): a 3D packing with walls, not the lattices
  for (int i = 2; i + 1 < argc; i += 2) {
    std::string a = argv[i], v = argv[i + 1];
    if (a == "--d50") d50 = std::atof(v.c_str());
    else if (a == "--count") count = std::atol(v.c_str());
    else if (a == "--steps") steps = std::atol(v.c_str());
    else if (a == "--threads") threads = parse_list(v);
    else if (a == "--n") ns = parse_list(v);
    else if (a == "--skin") skin = std::atof(v.c_str());
    else if (a == "--pwave") pwave = v == "1";
    else if (a == "--main-only") main_only = v == "1";
    else if (a == "--packing") packing = v;
    else if (a == "--write-packing") write_packing = v;
    else if (a == "--order") order = v;
    else if (a == "--scalar-loops") dem::set_scalar_loops(v == "1");
    else if (a == "--cases") cases = v;
    else if (a == "--packing3d") packing3d_file = v;
    else if (a == "--clock") g_cpu_clock = v == "cpu";
    else if (a == "--orientations") g_orientations = v != "0";
  }
  std::printf("case,variant,grains,threads,contacts_per_grain,particle_steps_per_s,bytes_per_grain\n");
  if (mode == "scene") {
    dem::EarthPressureParams p;
    p.d50 = d50;
    p.count = count > 0 ? count : (d50 < 0.0015 ? 62600 : d50 < 0.003 ? 15600 : 2600);
    p.numerics.skin = skin;  // 0: the scene's (dem::quasi_static_skin)
    dem::EarthPressureScene sc;
    // a settled packing, cached in a CSV (x,y,r of the free grains) so that repeated runs skip
    // the settling: the throughput is that of the dense body being pushed
    char cache[256];
    // lines "x,y,r,kind": kind 0 a free grain, 1 a bottom grain, 2 a wall grain (the boundary
    // grains are rebuilt by the scene; they are in the file for bench/yade/compare.sh)
    std::snprintf(cache, sizeof cache, "/tmp/demd_bench_packing_v3_%g_%zu.csv", d50, p.count);
    if (!packing.empty()) {
      // the free grains of a packing file: a result file's first frame (the settled body at the
      // start of the push) or a CSV x,y,z,r; the scene places its boundary grains around them
      api::Packing pk;
      std::string perr;
      if (!api::read_packing(packing, &pk, &perr, -2)) {
        std::fprintf(stderr, "--packing: %s\n", perr.c_str());
        return 1;
      }
      p.given_x = pk.x; p.given_y = pk.y; p.given_r = pk.r;
    } else if (FILE* f = std::fopen(cache, "r")) {
      double x, y, r;
      int kind;
      while (std::fscanf(f, "%lf,%lf,%lf,%d", &x, &y, &r, &kind) == 4) {
        if (kind != 0) continue;
        p.given_x.push_back(x); p.given_y.push_back(y); p.given_r.push_back(r);
      }
      std::fclose(f);
    }
    if (order != "as-is") {
      // the free grains given in another order: along a Morton (Z) curve of cells of d50, or at
      // random, to measure what their order in memory costs
      std::vector<std::size_t> idx(p.given_r.size());
      for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
      if (order == "shuffle") {
        uint64_t z = 12345;
        for (std::size_t i = idx.size(); i > 1; --i) {
          z = z * 6364136223846793005ULL + 1442695040888963407ULL;
          std::swap(idx[i - 1], idx[(z >> 33) % i]);
        }
      } else if (order == "morton") {
        auto spread = [](uint64_t v) {  // the bits of v at the even positions
          v &= 0xffffffff;
          v = (v | (v << 16)) & 0x0000ffff0000ffffULL;
          v = (v | (v << 8)) & 0x00ff00ff00ff00ffULL;
          v = (v | (v << 4)) & 0x0f0f0f0f0f0f0f0fULL;
          v = (v | (v << 2)) & 0x3333333333333333ULL;
          return (v | (v << 1)) & 0x5555555555555555ULL;
        };
        std::vector<uint64_t> key(idx.size());
        for (std::size_t i = 0; i < idx.size(); ++i)
          key[i] = spread(uint64_t(std::max(0.0, p.given_x[i] / d50))) |
                   (spread(uint64_t(std::max(0.0, p.given_y[i] / d50))) << 1);
        std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
      } else {
        std::fprintf(stderr, "--order: as-is, morton or shuffle\n");
        return 1;
      }
      auto permute = [&](std::vector<double>& v) {
        if (v.empty()) return;
        std::vector<double> w(v.size());
        for (std::size_t i = 0; i < idx.size(); ++i) w[i] = v[idx[i]];
        v.swap(w);
      };
      permute(p.given_x); permute(p.given_y); permute(p.given_z); permute(p.given_r);
    }
    const std::string err = dem::build_earth_pressure(p, &sc);
    if (!err.empty()) { std::fprintf(stderr, "%s\n", err.c_str()); return 1; }
    // the grains as "x,y,r,kind" lines, the cache's format (kind 0 free, 1 bottom, 2 wall)
    auto write_grains = [&](const char* path) {
      FILE* f = std::fopen(path, "w");
      if (!f) return false;
      for (std::size_t i = 0; i < sc.push.size(); ++i)
        std::fprintf(f, "%.17g,%.17g,%.17g,%d\n", sc.state.x[i], sc.state.y[i], sc.push.radius[i],
                     sc.push.attached_wall[i] + 1);
      return std::fclose(f) == 0;
    };
    if (!write_packing.empty()) {
      // for bench/yade/k_compare.sh: the scene built around the given grains, for YADE
      if (!write_grains(write_packing.c_str())) { std::fprintf(stderr, "cannot write %s\n", write_packing.c_str()); return 1; }
      return 0;
    }
    if (p.given_r.empty()) {
      std::fprintf(stderr, "settling %zu grains (cached in %s)...\n", sc.push.size(), cache);
      // the runner's equilibrium criterion (api/job_runner.cc): unbalanced force below 0.01 and a
      // mean coordination of at least 3 (walls included), after 0.05 s; grains still falling have
      // few contacts and can make the ratio small on their own
      dem::Model& settle = sc.settle;
      settle.numerics.damping = 0.5;
      dem::choose_time_step(settle, sc.state);
      for (int k = 0; sc.state.time < 2.0; ++k) {
        dem::step(settle, sc.state);
        if (k % 2000 == 1999) {
          dem::choose_time_step(settle, sc.state);
          int64_t wc = 0;
          for (double fw : sc.state.wall_pairs.fn) wc += fw > 0;
          const double z = 2.0 * double(sc.state.contacts + wc) / double(sc.free_grains.size());
          if (sc.state.time > 0.05 && dem::unbalanced_force(settle, sc.state) < 0.01 && z >= 3.0) break;
        }
      }
      std::fprintf(stderr, "settled at t = %.3f s\n", sc.state.time);
      write_grains(cache);
    }
    // settle briefly with the paper's law (the cached packing was settled with its own)
    dem::choose_time_step(sc.push, sc.state);
    for (int k = 0; k < 2000; ++k) dem::step(sc.push, sc.state);
    sc.state.wall_vx[sc.wall] = p.wall_velocity;
    dem::set_skin(sc.push, sc.state, dem::quasi_static_skin(sc.push));  // as the runner's push
    if (pwave) sc.state.dt = 0.5 * dem::pwave_dt(sc.push);
    for (long t : threads) {
      dem::Model m = sc.push;
      m.numerics.threads = static_cast<int>(t);
      dem::State s = sc.state;
      const Measured r = measure(m, s, steps);
      std::printf("earth_pressure_d50_%gmm,%s,%zu,%ld,%.2f,%.4g,%zu\n", d50 * 1000, dem::step_variant(m).c_str(),
                  m.size(), t, r.contacts_per_grain, r.pps, r.bytes_per_grain);
      std::fflush(stdout);
    }
    if (main_only) return 0;
    // the same grains through the general 3D kernel, and without rolling resistance
    dem::Model m = sc.push;
    m.numerics.threads = 1;
    set_orientations(m.numerics, 0);  // (--orientations)
    dem::set_force_general_kernel(true);
    Measured r = measure(m, sc.state, steps);
    std::printf("earth_pressure_d50_%gmm,%s(forced),%zu,1,%.2f,%.4g,%zu\n", d50 * 1000, dem::step_variant(m).c_str(),
                m.size(), r.contacts_per_grain, r.pps, r.bytes_per_grain);
    dem::set_force_general_kernel(false);
    m.numerics.rolling = false;
    r = measure(m, sc.state, steps);
    std::printf("earth_pressure_d50_%gmm,%s,%zu,1,%.2f,%.4g,%zu\n", d50 * 1000, dem::step_variant(m).c_str(),
                m.size(), r.contacts_per_grain, r.pps, r.bytes_per_grain);
    return 0;
  }
  if (!packing3d_file.empty()) {
    dem::Model m;
    dem::State s;
    if (!packing3d(packing3d_file, m, s)) return 1;
    for (bool rolling : {true, false}) {
      m.numerics.rolling = rolling;
      for (long t : threads) {
        m.numerics.threads = static_cast<int>(t);
        const Measured r = measure(m, s, steps);
        std::printf("packing3d,%s,%zu,%ld,%.2f,%.4g,%zu\n", dem::step_variant(m).c_str(), m.size(), t,
                    r.contacts_per_grain, r.pps, r.bytes_per_grain);
        std::fflush(stdout);
      }
    }
    return 0;
  }
  for (long n : ns) {
    for (bool planar : {true, false}) {
      if (cases.find(planar ? "layer" : "box3d") == std::string::npos) continue;
      dem::Model m;
      dem::State s;
      std::fprintf(stderr, "packing %ld grains (%s)...\n", n, planar ? "layer" : "3d");
      dense_packing(static_cast<std::size_t>(n), planar, m, s);
      if (!write_packing.empty()) {
        // for bench/liggghts/box3d_throughput.py: the time step, material and walls as "# key
        // value" lines, then the grains as "x,y,z,r" lines (the first case's lattice only)
        FILE* f = std::fopen(write_packing.c_str(), "w");
        if (!f) { std::fprintf(stderr, "cannot write %s\n", write_packing.c_str()); return 1; }
        std::fprintf(f, "# dt %.17g\n# E_c %.17g\n# nu_c %.17g\n# friction_deg %.17g\n# density %.17g\n",
                     s.dt, m.material.E_c, m.material.nu_c,
                     m.material.friction_deg, m.material.density);
        std::fprintf(f, "# skin %.17g\n", s.skin);
        for (const dem::Wall& w : m.walls)
          std::fprintf(f, "# wall %g %g %g %.17g %.17g %.17g %.17g\n", w.normal[0], w.normal[1], w.normal[2],
                       w.point[0], w.point[1], w.point[2], w.friction_deg);
        for (std::size_t i = 0; i < m.size(); ++i)
          std::fprintf(f, "%.17g,%.17g,%.17g,%.17g\n", s.x[i], s.y[i], s.z[i], m.radius[i]);
        return std::fclose(f) == 0 ? 0 : 1;
      }
      for (bool rolling : {true, false}) {
        m.numerics.rolling = rolling;
        for (long t : threads) {
          m.numerics.threads = static_cast<int>(t);
          const long st = std::max<long>(20, steps * 2000 / std::max<long>(n, 2000));
          const Measured r = measure(m, s, st);
          std::printf("%s,%s,%zu,%ld,%.2f,%.4g,%zu\n", planar ? "layer" : "box3d", dem::step_variant(m).c_str(),
                      m.size(), t, r.contacts_per_grain, r.pps, r.bytes_per_grain);
          std::fflush(stdout);
        }
      }
    }
  }
  return 0;
}
