// result_reader.cc: the readers of result_file.h.
#include <hdf5.h>

#include <algorithm>
#include <cstring>

#include <nlohmann/json.hpp>

#include "api/hdf5_io.h"
#include "api/result_file.h"

namespace api {

using namespace h5;


bool read_result_series(const std::string& path, ResultSeries* series, std::string* err) {
  H5Lock lock;
  try {
    Hid f = open_file_ro(path);
    ResultSeries out;
    if (H5Lexists(f, "series", H5P_DEFAULT) <= 0) fail(path + " has no /series");
    Hid g(H5Gopen2(f, "series", H5P_DEFAULT), H5Gclose, "cannot open /series");
    for (const std::string& name : list_links(g, true)) {
      std::vector<hsize_t> dims;
      std::vector<double> v = read_array<double>(g, name, &dims);
      if (dims.size() != 1) fail("/series/" + name + " is not one-dimensional");
      Hid ds(H5Dopen2(g, name.c_str(), H5P_DEFAULT), H5Dclose, "open " + name);
      out.units.push_back(H5Aexists(ds, "units") > 0 ? read_string_attr(ds, "units") : "");
      out.names.push_back(name);
      out.columns.push_back(std::move(v));
    }
    *series = std::move(out);
    return true;
  } catch (const Error& e) {
    set_err(err, e.what());
    return false;
  }
}

bool read_frame_indices(const std::string& path, std::vector<int>* indices, std::string* err) {
  H5Lock lock;
  try {
    Hid f = open_file_ro(path);
    *indices = frame_numbers(f);
    return true;
  } catch (const Error& e) {
    set_err(err, e.what());
    return false;
  }
}

bool read_frame(const std::string& path, int frame_index, dem::Frame* frame, std::string* err) {
  H5Lock lock;
  try {
    Hid f = open_file_ro(path);
    int idx = resolve_frame(f, frame_index, path);
    Hid g(H5Gopen2(f, ("frames/" + frame_name(idx)).c_str(), H5P_DEFAULT), H5Gclose,
          "cannot open frame " + std::to_string(idx));
    dem::Frame out;
    out.index = read_attr_value<int32_t>(g, "index");
    out.step = read_attr_value<int64_t>(g, "step");
    out.time = read_attr_value<double>(g, "time");
    out.u_over_h = read_attr_value<double>(g, "u_over_h");
    out.layer_depth = H5Aexists(g, "layer_depth") > 0 ? read_attr_value<double>(g, "layer_depth")
                                                      : 0.0;
    std::vector<hsize_t> dims;
    out.x = read_array<double>(g, "grains/x", &dims);
    if (dims.size() != 1) fail("grains/x is not one-dimensional");
    const std::size_t n = out.x.size();
    out.id = read_vector<uint32_t>(g, "grains/id", n);
    out.y = read_vector<double>(g, "grains/y", n);
    out.r = read_vector<double>(g, "grains/r", n);
    if (H5Lexists(g, "grains/z", H5P_DEFAULT) > 0) out.z = read_vector<double>(g, "grains/z", n);
    out.vx = read_vector<double>(g, "grains/vx", n);
    out.vy = read_vector<double>(g, "grains/vy", n);
    out.omega_deg = read_vector<double>(g, "grains/omega_deg", n);
    out.dx = read_vector<double>(g, "grains/dx", n);
    out.dy = read_vector<double>(g, "grains/dy", n);
    out.ci = read_array<uint32_t>(g, "contacts/i", &dims);
    const std::size_t nc = out.ci.size();
    out.cj = read_vector<uint32_t>(g, "contacts/j", nc);
    out.fn = read_vector<double>(g, "contacts/fn", nc);
    out.fx = read_vector<double>(g, "contacts/fx", nc);
    out.fy = read_vector<double>(g, "contacts/fy", nc);
    for (std::size_t k = 0; k < nc; ++k)
      if (out.ci[k] >= n || out.cj[k] >= n)
        fail("frame " + std::to_string(idx) + ": contact " + std::to_string(k) +
             " refers to a grain beyond the " + std::to_string(n) + " grains");
    *frame = std::move(out);
    return true;
  } catch (const Error& e) {
    set_err(err, e.what());
    return false;
  }
}

bool read_frame_extras(const std::string& path, int frame_index, FrameExtras* extras,
                       std::string* err) {
  H5Lock lock;
  try {
    Hid f = open_file_ro(path);
    int idx = resolve_frame(f, frame_index, path);
    Hid g(H5Gopen2(f, ("frames/" + frame_name(idx)).c_str(), H5P_DEFAULT), H5Gclose,
          "cannot open frame " + std::to_string(idx));
    FrameExtras out;
    std::vector<hsize_t> dims;
    out.contact_strong = read_array<uint8_t>(g, "contacts/strong", &dims);
    out.chain_id = read_array<int32_t>(g, "grains/chain_id", &dims);
    out.vortices_json = read_string_dataset(g, "vortices");
    out.shear_json = read_string_dataset(g, "shear_zones");
    Hid gg(H5Gopen2(g, "grids", H5P_DEFAULT), H5Gclose, "no grids group");
    for (const std::string& name : list_links(gg, false)) {
      GridField gf;
      gf.name = name;
      gf.values = read_array<double>(gg, name, &dims);
      if (dims.size() != 2) fail("grid " + name + " is not two-dimensional");
      gf.ny = static_cast<int>(dims[0]);
      gf.nx = static_cast<int>(dims[1]);
      Hid ds(H5Dopen2(gg, name.c_str(), H5P_DEFAULT), H5Dclose, "open grid " + name);
      std::vector<double> o = read_attr_values<double>(ds, "origin");
      std::vector<double> s = read_attr_values<double>(ds, "spacing");
      if (o.size() != 2 || s.size() != 2) fail("grid " + name + ": bad origin or spacing");
      gf.origin[0] = o[0];
      gf.origin[1] = o[1];
      gf.spacing[0] = s[0];
      gf.spacing[1] = s[1];
      gf.units = read_string_attr(ds, "units");
      out.grids.push_back(std::move(gf));
    }
    *extras = std::move(out);
    return true;
  } catch (const Error& e) {
    set_err(err, e.what());
    return false;
  }
}

namespace {

std::string read_root_string(const std::string& path, const char* name, std::string* err) {
  H5Lock lock;
  try {
    Hid f = open_file_ro(path);
    if (H5Lexists(f, name, H5P_DEFAULT) <= 0) fail(path + " has no /" + name);
    return read_string_dataset(f, name);
  } catch (const Error& e) {
    set_err(err, e.what());
    return "";
  }
}

}  // namespace

std::string read_job_json(const std::string& path, std::string* err) {
  return read_root_string(path, "job", err);
}

std::string read_summary_json(const std::string& path, std::string* err) {
  return read_root_string(path, "summary", err);
}

}  // namespace api
