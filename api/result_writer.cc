// result_writer.cc: ResultWriter (result_file.h): the HDF5 file of a run, written under a
// temporary name and renamed into place with its XDMF file. Layout: docs/results.md.
#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <set>

#include <nlohmann/json.hpp>

#include "api/hdf5_io.h"
#include "api/result_file.h"
#include "api/result_writer_impl.h"

namespace api {

using namespace h5;

namespace {

std::string dir_name(const std::string& path) {
  std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

bool fsync_path(const std::string& path, bool directory, std::string* why) {
  int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) {
    *why = "cannot open " + path + " to fsync: " + std::strerror(errno);
    return false;
  }
  int rc = ::fsync(fd);
  int e = errno;
  ::close(fd);
  if (rc != 0 && !directory) {  // some file systems refuse fsync on directories; not fatal
    *why = "fsync " + path + ": " + std::strerror(e);
    return false;
  }
  return true;
}

bool valid_name(const std::string& s) {
  return !s.empty() && s.find('/') == std::string::npos && s != "." && s != "..";
}

}  // namespace

std::string xdmf_path_for(const std::string& path_h5) {
  std::size_t slash = path_h5.find_last_of('/');
  std::size_t dot = path_h5.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash) ||
      dot == (slash == std::string::npos ? 0 : slash + 1))
    return path_h5 + ".xdmf";
  return path_h5.substr(0, dot) + ".xdmf";
}


ResultWriter::ResultWriter() : impl_(new Impl) {}

ResultWriter::~ResultWriter() {
  if (impl_->open) {
    H5Lock lock;
    impl_->abandon();
  }
}

bool ResultWriter::ok() const { return impl_->error.empty(); }
const std::string& ResultWriter::error() const { return impl_->error; }
bool ResultWriter::is_open() const { return impl_->open; }

bool ResultWriter::open(const std::string& path_h5, std::string* err) {
  if (impl_->open) {
    set_err(err, "result writer already open (" + impl_->final_path + ")");
    return false;
  }
  if (path_h5.empty()) {
    set_err(err, "empty result file path");
    return false;
  }
  *impl_ = Impl();
  impl_->final_path = path_h5;
  impl_->tmp_path = path_h5 + ".tmp";
  impl_->xdmf_final = xdmf_path_for(path_h5);
  impl_->xdmf_tmp = impl_->xdmf_final + ".tmp";
  H5Lock lock;
  try {
    Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose, "H5Pcreate");
    // Close every object with the file, so a failed close cannot leave the file open.
    check(H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG), "H5Pset_fclose_degree");
    errno = 0;
    hid_t f = H5Fcreate(impl_->tmp_path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    if (f < 0)
      fail("cannot create " + impl_->tmp_path + ": " +
           (errno ? std::strerror(errno) : "HDF5 error") +
           " (does the directory exist and is it writable?)");
    impl_->file = f;
    impl_->open = true;
    attr_string(f, "format", kFormat);
    attr_value<int32_t>(f, "format_version", kFormatVersion);
    Hid frames = create_group(f, "frames");
  } catch (const Error& e) {
    impl_->abandon();
    set_err(err, e.what());
    *impl_ = Impl();
    return false;
  }
  return true;
}

void ResultWriter::write_job(const std::string& job_json) {
  if (!impl_->open || !impl_->error.empty()) return;
  if (!nlohmann::json::accept(job_json)) {
    impl_->record("write_job: the job is not valid JSON");
    return;
  }
  H5Lock lock;
  try {
    write_string_dataset(impl_->file, "job", job_json, "json");
    impl_->have_job = true;
  } catch (const Error& e) {
    impl_->record(std::string("write_job: ") + e.what());
  }
}

void ResultWriter::write_summary(const std::string& summary_json) {
  if (!impl_->open || !impl_->error.empty()) return;
  if (!nlohmann::json::accept(summary_json)) {
    impl_->record("write_summary: the summary is not valid JSON");
    return;
  }
  H5Lock lock;
  try {
    write_string_dataset(impl_->file, "summary", summary_json, "json");
    impl_->have_summary = true;
    // K and what is known of its error, as attributes of the file (docs/results.md)
    const nlohmann::json sum = nlohmann::json::parse(summary_json);
    const nlohmann::json& ke = sum.contains("K_error") ? sum["K_error"] : nlohmann::json();
    for (const char* k : {"K_max", "K_residual"}) {
      if (!sum.contains(k) || !sum[k].is_number()) continue;
      const std::string name = k;
      attr_value<double>(impl_->file, name.c_str(), sum[k].get<double>());
      if (!ke.is_object() || !ke.value("applies", false) || !ke.contains(k)) continue;
      const nlohmann::json& e = ke[k];
      for (const char* f : {"quasi_static", "bias_pct", "packing_scatter_pct", "limit_uncertainty_pct"})
        if (e.contains(f) && e[f].is_number())
          attr_value<double>(impl_->file, (name + "_" + f).c_str(), e[f].get<double>());
      if (e.contains("interval_95") && e["interval_95"].is_array()) {
        const double iv[2] = {e["interval_95"][0].get<double>(), e["interval_95"][1].get<double>()};
        attr_values<double>(impl_->file, (name + "_interval_95").c_str(), iv, 2);
      }
    }
  } catch (const Error& e) {
    impl_->record(std::string("write_summary: ") + e.what());
  }
}

void ResultWriter::write_series(const ResultSeries& s) {
  if (!impl_->open || !impl_->error.empty()) return;
  std::size_t m = s.names.size();
  if (s.columns.size() != m || (!s.units.empty() && s.units.size() != m)) {
    impl_->record("write_series: " + std::to_string(m) + " names but " +
                  std::to_string(s.columns.size()) + " columns and " +
                  std::to_string(s.units.size()) + " units");
    return;
  }
  std::set<std::string> seen;
  for (std::size_t k = 0; k < m; ++k) {
    if (!valid_name(s.names[k])) {
      impl_->record("write_series: bad column name \"" + s.names[k] +
                    "\" (empty or containing '/')");
      return;
    }
    if (!seen.insert(s.names[k]).second) {
      impl_->record("write_series: duplicate column name \"" + s.names[k] + "\"");
      return;
    }
    if (s.columns[k].size() != s.columns[0].size()) {
      impl_->record("write_series: column \"" + s.names[k] + "\" has " +
                    std::to_string(s.columns[k].size()) + " values, column \"" + s.names[0] +
                    "\" has " + std::to_string(s.columns[0].size()));
      return;
    }
  }
  H5Lock lock;
  try {
    delete_if_exists(impl_->file, "series");
    Hid g = create_group(impl_->file, "series", /*track_order=*/true);
    for (std::size_t k = 0; k < m; ++k)
      write_vector<double>(g, s.names[k], s.columns[k], s.units.empty() ? "" : s.units[k]);
    impl_->have_series = true;
  } catch (const Error& e) {
    impl_->record(std::string("write_series: ") + e.what());
  }
}

void ResultWriter::write_frame(const dem::Frame& f, const FrameExtras& ex) {
  if (!impl_->open || !impl_->error.empty()) return;
  H5Lock lock;
  try {
    impl_->frame(f, ex);
  } catch (const Error& e) {
    impl_->record("write_frame " + std::to_string(f.index) + ": " + e.what());
  }
}

void ResultWriter::Impl::frame(const dem::Frame& f, const FrameExtras& ex) {
  const std::size_t n = f.x.size(), nc = f.ci.size();
  auto need = [](const char* what, std::size_t got, std::size_t want, bool optional) {
    if (got == want || (optional && got == 0)) return;
    fail(std::string(what) + " has " + std::to_string(got) + " values, expected " +
         std::to_string(want) + (optional ? " (or none)" : ""));
  };
  if (f.index < 0) fail("negative frame index");
  need("y", f.y.size(), n, false);
  need("r", f.r.size(), n, false);
  need("z", f.z.size(), n, true);
  need("id", f.id.size(), n, true);
  need("vx", f.vx.size(), n, true);
  need("vy", f.vy.size(), n, true);
  need("omega_deg", f.omega_deg.size(), n, true);
  need("dx", f.dx.size(), n, true);
  need("dy", f.dy.size(), n, true);
  need("cj", f.cj.size(), nc, false);
  need("fn", f.fn.size(), nc, false);
  need("fx", f.fx.size(), nc, true);
  need("fy", f.fy.size(), nc, true);
  need("contact_strong", ex.contact_strong.size(), nc, true);
  need("chain_id", ex.chain_id.size(), n, true);
  for (std::size_t k = 0; k < nc; ++k)
    if (f.ci[k] >= n || f.cj[k] >= n)
      fail("contact " + std::to_string(k) + " joins grains " + std::to_string(f.ci[k]) + " and " +
           std::to_string(f.cj[k]) + " but the frame has " + std::to_string(n) + " grains");
  std::set<std::string> grid_names;
  for (const GridField& g : ex.grids) {
    if (!valid_name(g.name)) fail("bad grid name \"" + g.name + "\"");
    if (!grid_names.insert(g.name).second) fail("duplicate grid \"" + g.name + "\"");
    if (g.nx <= 0 || g.ny <= 0) fail("grid " + g.name + " has no cells");
    if (g.values.size() != static_cast<std::size_t>(g.nx) * static_cast<std::size_t>(g.ny))
      fail("grid " + g.name + " has " + std::to_string(g.values.size()) + " values, expected " +
           std::to_string(g.nx) + " x " + std::to_string(g.ny));
    for (int d = 0; d < 2; ++d)
      if (!(std::isfinite(g.origin[d]) && std::isfinite(g.spacing[d]) && g.spacing[d] > 0))
        fail("grid " + g.name + " has a bad origin or spacing");
  }
  const std::string vort = ex.vortices_json.empty() ? "[]" : ex.vortices_json;
  const std::string shear = ex.shear_json.empty() ? "[]" : ex.shear_json;
  if (!nlohmann::json::accept(vort)) fail("vortices_json is not valid JSON");
  if (!nlohmann::json::accept(shear)) fail("shear_json is not valid JSON");

  const std::string name = frame_name(f.index);
  Hid frames_group(H5Gopen2(file, "frames", H5P_DEFAULT), H5Gclose, "cannot open /frames");
  if (H5Lexists(frames_group, name.c_str(), H5P_DEFAULT) > 0)
    fail("frame " + name + " was already written");
  Hid g = create_group(frames_group, name);
  attr_value<int32_t>(g, "index", f.index);
  attr_value<int64_t>(g, "step", f.step);
  attr_value<double>(g, "time", f.time);
  attr_value<double>(g, "u_over_h", f.u_over_h);
  attr_value<double>(g, "layer_depth", f.layer_depth);
  attr_value<int64_t>(g, "n_grains", static_cast<int64_t>(n));
  attr_value<int64_t>(g, "n_contacts", static_cast<int64_t>(nc));

  auto or_zero = [n](const std::vector<double>& v) {
    return v.empty() ? std::vector<double>(n, 0.0) : v;
  };
  {
    Hid gr = create_group(g, "grains");
    std::vector<uint32_t> id = f.id;
    if (id.empty())
      for (std::size_t k = 0; k < n; ++k) id.push_back(static_cast<uint32_t>(k));
    std::vector<double> vx = or_zero(f.vx), vy = or_zero(f.vy), om = or_zero(f.omega_deg),
                        dx = or_zero(f.dx), dy = or_zero(f.dy);
    std::vector<int32_t> chain = ex.chain_id.empty() ? std::vector<int32_t>(n, -1) : ex.chain_id;
    write_vector<uint32_t>(gr, "id", id, "1");
    write_vector<double>(gr, "x", f.x, "m");
    write_vector<double>(gr, "y", f.y, "m");
    write_vector<double>(gr, "r", f.r, "m");
    if (!f.z.empty()) write_vector<double>(gr, "z", f.z, "m");  // a 3D model's
    write_vector<double>(gr, "vx", vx, "m/s");
    write_vector<double>(gr, "vy", vy, "m/s");
    write_vector<double>(gr, "omega_deg", om, "deg");
    write_vector<double>(gr, "dx", dx, "m");
    write_vector<double>(gr, "dy", dy, "m");
    write_vector<int32_t>(gr, "chain_id", chain, "1");
    std::vector<double> xyz(3 * n);
    auto join3 = [&](const std::vector<double>& a, const std::vector<double>& b) {
      for (std::size_t k = 0; k < n; ++k) {
        xyz[3 * k] = a[k];
        xyz[3 * k + 1] = b[k];
        xyz[3 * k + 2] = 0;
      }
    };
    join3(f.x, f.y);
    for (std::size_t k = 0; k < f.z.size(); ++k) xyz[3 * k + 2] = f.z[k];  // a 3D model's
    write_array<double>(gr, "position", xyz.data(), {n, 3}, "m");
    join3(vx, vy);
    write_array<double>(gr, "velocity", xyz.data(), {n, 3}, "m/s");
    join3(dx, dy);
    write_array<double>(gr, "displacement", xyz.data(), {n, 3}, "m");
    std::vector<int32_t> vertex(n);
    for (std::size_t k = 0; k < n; ++k) vertex[k] = static_cast<int32_t>(k);
    write_vector<int32_t>(gr, "vertex", vertex, "1");
  }
  {
    Hid c = create_group(g, "contacts");
    double mean = 0;
    for (double v : f.fn) mean += v;
    if (nc) mean /= static_cast<double>(nc);
    attr_value<double>(c, "mean_fn", mean);
    std::vector<uint8_t> strong = ex.contact_strong;
    if (strong.empty())
      for (double v : f.fn) strong.push_back(v > mean ? 1 : 0);
    std::vector<double> fx = f.fx.empty() ? std::vector<double>(nc, 0.0) : f.fx;
    std::vector<double> fy = f.fy.empty() ? std::vector<double>(nc, 0.0) : f.fy;
    write_vector<uint32_t>(c, "i", f.ci, "1");
    write_vector<uint32_t>(c, "j", f.cj, "1");
    write_vector<double>(c, "fn", f.fn, "N");
    write_vector<double>(c, "fx", fx, "N");
    write_vector<double>(c, "fy", fy, "N");
    write_vector<uint8_t>(c, "strong", strong, "1");
    std::vector<int32_t> ij(2 * nc);
    for (std::size_t k = 0; k < nc; ++k) {
      ij[2 * k] = static_cast<int32_t>(f.ci[k]);
      ij[2 * k + 1] = static_cast<int32_t>(f.cj[k]);
    }
    write_array<int32_t>(c, "ij", ij.data(), {nc, 2}, "1");
    std::vector<double> force(3 * nc);
    for (std::size_t k = 0; k < nc; ++k) {
      force[3 * k] = fx[k];
      force[3 * k + 1] = fy[k];
      force[3 * k + 2] = 0;
    }
    write_array<double>(c, "force", force.data(), {nc, 3}, "N");
  }
  FrameMeta meta{f.index, f.time, f.u_over_h, n, nc, {}};
  {
    Hid gg = create_group(g, "grids");
    for (const GridField& gf : ex.grids) {
      write_array<double>(gg, gf.name, gf.values.data(),
                          {static_cast<hsize_t>(gf.ny), static_cast<hsize_t>(gf.nx)}, gf.units);
      Hid ds(H5Dopen2(gg, gf.name.c_str(), H5P_DEFAULT), H5Dclose, "reopen grid " + gf.name);
      attr_values<double>(ds, "origin", gf.origin, 2);
      attr_values<double>(ds, "spacing", gf.spacing, 2);
      attr_string(ds, "centering", "node");
      GridMeta gm{gf.name, gf.nx, gf.ny, {gf.origin[0], gf.origin[1]},
                  {gf.spacing[0], gf.spacing[1]}};
      meta.grids.push_back(gm);
    }
  }
  write_string_dataset(g, "vortices", vort, "json");
  write_string_dataset(g, "shear_zones", shear, "json");
  check(H5Fflush(file, H5F_SCOPE_LOCAL), "H5Fflush");
  frames.push_back(std::move(meta));
}

bool ResultWriter::close(std::string* err) {
  Impl& im = *impl_;
  if (!im.open) {
    set_err(err, "result writer is not open");
    return false;
  }
  H5Lock lock;
  if (im.error.empty()) {
    try {
      if (!im.have_job) write_string_dataset(im.file, "job", "{}", "json");
      if (!im.have_summary) write_string_dataset(im.file, "summary", "{}", "json");
      if (!im.have_series) Hid g = create_group(im.file, "series", true);
      check(H5Fflush(im.file, H5F_SCOPE_GLOBAL), "H5Fflush");
      hid_t f = im.file;
      im.file = -1;
      check(H5Fclose(f), "cannot close " + im.tmp_path);
    } catch (const Error& e) {
      im.record(std::string("close: ") + e.what());
    }
  }
  std::string why;
  if (im.error.empty() && !fsync_path(im.tmp_path, false, &why)) im.record(why);
  if (im.error.empty()) {
    std::string text = im.xdmf();
    FILE* fp = std::fopen(im.xdmf_tmp.c_str(), "wb");
    if (!fp) {
      im.record("cannot create " + im.xdmf_tmp + ": " + std::strerror(errno));
    } else {
      bool good = std::fwrite(text.data(), 1, text.size(), fp) == text.size();
      good = std::fflush(fp) == 0 && good;
      good = ::fsync(fileno(fp)) == 0 && good;
      good = std::fclose(fp) == 0 && good;
      if (!good) im.record("cannot write " + im.xdmf_tmp + ": " + std::strerror(errno));
    }
  }
  if (im.error.empty() && std::rename(im.tmp_path.c_str(), im.final_path.c_str()) != 0)
    im.record("cannot rename " + im.tmp_path + " to " + im.final_path + ": " +
              std::strerror(errno));
  if (im.error.empty() && std::rename(im.xdmf_tmp.c_str(), im.xdmf_final.c_str()) != 0)
    im.record("cannot rename " + im.xdmf_tmp + " to " + im.xdmf_final + ": " +
              std::strerror(errno));
  if (!im.error.empty()) {
    im.abandon();
    set_err(err, im.error);
    return false;
  }
  fsync_path(dir_name(im.final_path), true, &why);
  im.open = false;
  return true;
}

}  // namespace api
