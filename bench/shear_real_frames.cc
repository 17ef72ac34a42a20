// shear_real_frames.cc: prints the shear-zone estimates (find_shear_zones) on the last frame of
// each validation run in DIR/<run>/frames (default DIR: out/validation, written by
// scripts/validation.sh). With a second argument OUT it also writes OUT/<run>.json with the
// curved zone's path and ridge, which scripts/shear_overlay.py draws:
//   build/bench/dem_shear_real_frames out/validation /tmp/shear
//   python3 scripts/shear_overlay.py /tmp/shear/*.json
// With --zones [--min-significance S] RUN_DIR... it prints, as one markdown table, the zones
// wherever they form (find_ridge_zones, core/analysis_zones.h; S replaces its bar of 5, to see
// the weaker candidates) on the last frame of each run folder given:
//   build/bench/dem_shear_real_frames --zones out/zones/L0.4_s1 ...
// A diagnostic for reading by eye, not a check: runs that are missing are skipped.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/analysis_shear.h"
#include "core/analysis_zones.h"

namespace {

using nlohmann::json;

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return json();
  std::stringstream ss;
  ss << in.rdbuf();
  return json::parse(ss.str(), nullptr, false);
}

std::vector<double> doubles(const json& j) {
  std::vector<double> out;
  if (j.is_array()) {
    for (const json& v : j) out.push_back(v.is_number() ? v.get<double>() : NAN);
  }
  return out;
}

// The omega^c grid of the last frame of the frames in DIR (DIR/index.json and its rotation.json),
// with the frame's body [x0, y0, x1, y1] [m], its u/h and its folder; false where there is none.
bool last_frame_grid(const std::string& dir, dem::Grid& g, std::vector<double>& body, double& u,
                     std::string& frame_dir) {
  const json index = read_json(dir + "index.json");
  if (!index.is_array() || index.empty()) return false;
  const json& last = index.back();
  body = doubles(last.value("body", json()));
  if (!last.contains("frame") || body.size() != 4) return false;
  char name[16];
  std::snprintf(name, sizeof name, "%06d", last["frame"].get<int>());
  frame_dir = dir + name;
  const json rot = read_json(frame_dir + "/rotation.json");
  if (!rot.is_object()) return false;
  g = dem::Grid{};
  g.nx = rot.at("nx").get<int>();
  g.ny = rot.at("ny").get<int>();
  const std::vector<double> o = doubles(rot.at("origin")), sp = doubles(rot.at("spacing"));
  g.origin_x = o.at(0);
  g.origin_y = o.at(1);
  g.spacing_x = sp.at(0);
  g.spacing_y = sp.at(1);
  g.window_x = g.window_y = rot.at("window").is_array() ? rot["window"].at(0).get<double>()
                                                        : rot.at("window").get<double>();
  g.values = doubles(rot.at("values"));
  for (double c : doubles(rot.at("counts"))) g.counts.push_back(static_cast<int>(c));
  u = last.value("u_over_h", 0.0);
  return true;
}

// --zones: the ridge zones of each run folder's last frame, one table row per zone.
int print_zones(int argc, char** argv) {
  std::printf("| run | u/h | zone | sign | start x, y [m] | end x, y [m] | length [m] | inclination "
              "[deg] | chord [deg] | thickness at half height [d50] | thickness above 5 deg [d50] | "
              "mean omega^c [deg] | peak [deg] | significance |\n");
  std::string rule = "|";
  for (int c = 0; c < 14; ++c) rule += " --- |";
  std::printf("%s\n", rule.c_str());
  dem::RidgeZoneParams rp;
  int first = 2;
  if (argc > 3 && std::string(argv[2]) == "--min-significance") {
    rp.min_significance = std::atof(argv[3]);
    first = 4;
  }
  for (int a = first; a < argc; ++a) {
    std::string run = argv[a];
    while (!run.empty() && run.back() == '/') run.pop_back();
    dem::Grid g;
    std::vector<double> body;
    double u = 0;
    std::string fd;
    if (!last_frame_grid(run + "/frames/", g, body, u, fd)) {
      std::fprintf(stderr, "%s: no frames\n", run.c_str());
      continue;
    }
    const double d50 = g.window_x / 5;
    const dem::RidgeZones rz = dem::find_ridge_zones(g, rp);
    const std::string name = run.substr(run.find_last_of('/') + 1);
    if (rz.zones.empty()) std::printf("| %s | %.3f | none | | | | | | | | | | | |\n", name.c_str(), u);
    int k = 0;
    for (const dem::RidgeZone& z : rz.zones)
      std::printf("| %s | %.3f | %d | %+d | %.3f, %.3f | %.3f, %.3f | %.3f | %.1f | %.1f | %.1f | %.1f | "
                  "%.1f | %.1f | %.1f |\n",
                  name.c_str(), u, ++k, z.sign, z.start_x, z.start_y, z.end_x, z.end_y, z.length,
                  z.inclination_deg, z.chord_inclination_deg, z.thickness_fwhm / d50,
                  z.thickness / d50, z.mean_deg, z.peak_deg, z.significance);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--zones") return print_zones(argc, argv);
  if (argc > 3) {
    std::fprintf(stderr, "usage: dem_shear_real_frames [DIR [OUT]] | --zones [--min-significance S] RUN_DIR...\n");
    return 2;
  }
  const std::string root = argc > 1 ? argv[1] : "out/validation";
  const std::string dump = argc > 2 ? argv[2] : "";
  const char* runs[] = {"d5_default", "d5_seed2", "d5_frictionless_settle", "d5_fast", "d2_fast"};
  int done = 0;
  for (const char* run : runs) {
    const std::string dir = root + "/" + run + "/frames/";
    dem::Grid g;
    std::vector<double> body;
    double u = 0;
    std::string frame_dir;
    if (!last_frame_grid(dir, g, body, u, frame_dir)) continue;
    if (g.values.size() != static_cast<std::size_t>(g.nx) * g.ny ||
        g.counts.size() != g.values.size()) {
      std::fprintf(stderr, "%s: the rotation grid's sizes do not agree\n", run);
      return 1;
    }
    dem::ShearZoneParams p;
    p.wall_x = body[0];
    p.bottom_y = body[1];
    p.wall_top_y = 0.2;
    const dem::ShearZones zs = dem::find_shear_zones(g, p);
    const dem::CurvedZone& c = zs.curved;
    const double d50 = g.window_x / 5;
    std::printf(
        "%-24s u/h %.3f curved: found %d sign %+d incl fit %.1f chord %.1f ray %.1f start %.1f "
        "kappa*h %.2f | score %.2f sig %.2f noise %.2f frac %.2f | t %.2f d50 fwhm %.2f d50 "
        "peak %.1f surf %d\n%-24s radial: found %d sign %+d psi %.1f score %.2f sig %.2f len %.3f "
        "t %.2f d50 fwhm %.2f d50\n",
        run, u, c.found, c.sign, c.fit_inclination_deg, c.chord_inclination_deg,
        c.ray_inclination_deg, c.start_inclination_deg, c.curvature * (body[3] - body[1]), c.score,
        c.significance, c.noise, c.fraction_in_shear, c.thickness / d50, c.thickness_fwhm / d50,
        c.profile_peak, c.reaches_surface, "", zs.radial.found, zs.radial.sign,
        zs.radial.inclination_to_vertical_deg, zs.radial.score, zs.radial.significance,
        zs.radial.length, zs.radial.thickness / d50, zs.radial.thickness_fwhm / d50);
    if (!dump.empty()) {
      const json out = {{"frame_dir", frame_dir}, {"x", c.x}, {"y", c.y},
                        {"ridge_x", c.ridge_x}, {"ridge_y", c.ridge_y},
                        {"found", c.found}, {"incl", c.fit_inclination_deg},
                        {"t", c.thickness}, {"fwhm", c.thickness_fwhm}, {"wall_x", p.wall_x},
                        {"top_y", std::min(0.2, body[3])},
                        {"psi", zs.radial.inclination_to_vertical_deg},
                        {"radial_len", zs.radial.length}, {"radial_found", zs.radial.found}};
      std::ofstream(dump + "/" + run + ".json") << out.dump() << "\n";
    }
    ++done;
  }
  if (done == 0) std::fprintf(stderr, "no validation runs under %s\n", root.c_str());
  return 0;
}
