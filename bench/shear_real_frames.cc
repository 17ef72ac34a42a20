// shear_real_frames.cc: prints the shear-zone estimates (find_shear_zones) on the last frame of
// each validation run in DIR/<run>/frames (default DIR: out/validation, written by
// scripts/validation.sh). With a second argument OUT it also writes OUT/<run>.json with the
// curved zone's path and ridge, which scripts/shear_overlay.py draws:
//   build/bench/dem_shear_real_frames out/validation /tmp/shear
//   python3 scripts/shear_overlay.py /tmp/shear/*.json
// A diagnostic for reading by eye, not a check: runs that are missing are skipped.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/analysis_shear.h"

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

}  // namespace

int main(int argc, char** argv) {
  if (argc > 3) {
    std::fprintf(stderr, "usage: dem_shear_real_frames [DIR [OUT]]\n");
    return 2;
  }
  const std::string root = argc > 1 ? argv[1] : "out/validation";
  const std::string dump = argc > 2 ? argv[2] : "";
  const char* runs[] = {"d5_default", "d5_seed2", "d5_frictionless_settle", "d5_fast", "d2_fast"};
  int done = 0;
  for (const char* run : runs) {
    const std::string dir = root + "/" + run + "/frames/";
    const json index = read_json(dir + "index.json");
    if (!index.is_array() || index.empty()) continue;
    const json& last = index.back();
    const std::vector<double> body = doubles(last.value("body", json()));
    if (!last.contains("frame") || body.size() != 4) continue;
    char name[16];
    std::snprintf(name, sizeof name, "%06d", last["frame"].get<int>());
    const json rot = read_json(dir + name + "/rotation.json");
    if (!rot.is_object()) continue;
    dem::Grid g;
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
    const double u = last.value("u_over_h", 0.0);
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
      const json out = {{"frame_dir", dir + name}, {"x", c.x}, {"y", c.y},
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
