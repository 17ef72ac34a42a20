// sample_result.cc: writes a small synthetic result file (two frames of a 20 x 10 packing with
// a vortex-like fluctuation, a short series, grids and a vortex), on which scripts/figures.py
// can be tried by hand:
//   build/bench/dem_sample_result DIR && python3 scripts/figures.py DIR/result.h5 --out DIR/fig
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "api/result_file.h"
#include "core/frame.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: dem_sample_result DIR   (writes DIR/result.h5 and DIR/result.xdmf)\n");
    return 2;
  }
  const std::string path = std::string(argv[1]) + "/result.h5";
  api::ResultWriter w;
  std::string err;
  if (!w.open(path, &err)) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  w.write_job(R"({"name":"sample","grains":200})");
  api::ResultSeries s;
  s.names = {"u_over_h", "K", "contacts"};
  s.units = {"1", "1", "1"};
  s.columns.resize(3);
  for (int k = 0; k <= 50; ++k) {
    s.columns[0].push_back(0.002 * k);
    s.columns[1].push_back(0.3 + 0.2 * (1 - std::exp(-k / 10.0)));
    s.columns[2].push_back(400 - 0.5 * k);
  }
  w.write_series(s);
  // a 20 x 10 hexagonal-ish packing, a vortex-like fluctuation around the centre
  for (int fi = 0; fi < 2; ++fi) {
    dem::Frame f;
    f.index = fi;
    f.step = 1000 * fi;
    f.time = 0.1 * fi;
    f.u_over_h = 0.05 * fi;
    const double R = 0.001;
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 20; ++i) {
        double x = (2 * i + (j % 2)) * R, y = j * std::sqrt(3.0) * R;
        double cx = 0.02 - x, cy = 0.009 - y;
        f.id.push_back(static_cast<uint32_t>(f.x.size()));
        f.x.push_back(x);
        f.y.push_back(y);
        f.r.push_back(R * (0.95 + 0.05 * ((i + j) % 2)));
        f.vx.push_back(0);
        f.vy.push_back(0);
        f.omega_deg.push_back(80.0 * std::sin(0.5 * i + 0.7 * j) * fi);
        f.dx.push_back(1e-5 + 2e-6 * cy);
        f.dy.push_back(-2e-6 * cx);
      }
    const std::size_t n = f.x.size();
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) {
        double dx = f.x[a] - f.x[b], dy = f.y[a] - f.y[b];
        if (dx * dx + dy * dy < 4.1 * R * R) {
          f.ci.push_back(static_cast<uint32_t>(a));
          f.cj.push_back(static_cast<uint32_t>(b));
          double fn = 1 + std::fabs(std::sin(0.37 * static_cast<double>(a + 3 * b)));
          f.fn.push_back(fn);
          f.fx.push_back(fn * dx / (2 * R));
          f.fy.push_back(fn * dy / (2 * R));
        }
      }
    api::FrameExtras e;
    api::GridField rot{"rotation", "deg", 8, 4, {0, 0}, {0.005, 0.005}, {}};
    api::GridField vr{"void_ratio", "1", 8, 4, {0, 0}, {0.005, 0.005}, {}};
    for (int k = 0; k < 32; ++k) {
      rot.values.push_back(40.0 * std::sin(0.4 * k) * fi);
      vr.values.push_back(0.15 + 0.05 * std::cos(0.3 * k));
    }
    e.grids = {rot, vr};
    e.vortices_json = R"([{"x":0.02,"y":0.009,"diameter":0.008,"sense":"cw"}])";
    w.write_frame(f, e);
  }
  w.write_summary(R"({"steps":1000,"particles":200})");
  if (!w.close(&err)) {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  std::printf("%s\n", path.c_str());
  return 0;
}
