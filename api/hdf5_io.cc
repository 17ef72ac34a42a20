// hdf5_io.cc: see hdf5_io.h.
#include "api/hdf5_io.h"

#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace api::h5 {

std::mutex& h5_mutex() {
  static std::mutex m;
  return m;
}

[[noreturn]] void fail(const std::string& what) { throw Error(what); }

void check(herr_t status, const std::string& what) {
  if (status < 0) fail(what);
}

bool deflate_available() {
  static const bool avail = H5Zfilter_avail(H5Z_FILTER_DEFLATE) > 0;
  return avail;
}

Hid string_type(std::size_t len) {
  Hid t(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy");
  check(H5Tset_size(t, std::max<std::size_t>(1, len)), "H5Tset_size");
  check(H5Tset_strpad(t, H5T_STR_NULLPAD), "H5Tset_strpad");
  check(H5Tset_cset(t, H5T_CSET_UTF8), "H5Tset_cset");
  return t;
}

void attr_string(hid_t obj, const char* name, const std::string& value) {
  if (H5Aexists(obj, name) > 0) check(H5Adelete(obj, name), std::string("H5Adelete ") + name);
  Hid type = string_type(value.size());
  Hid space(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate");
  Hid attr(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
           std::string("cannot create attribute ") + name);
  std::string buf = value.empty() ? std::string(1, '\0') : value;
  check(H5Awrite(attr, type, buf.data()), std::string("cannot write attribute ") + name);
}

Hid create_group(hid_t loc, const std::string& name, bool track_order) {
  Hid gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "H5Pcreate");
  if (track_order)
    check(H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED),
          "H5Pset_link_creation_order");
  return Hid(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), H5Gclose,
             "cannot create group " + name);
}

void delete_if_exists(hid_t loc, const std::string& name) {
  if (H5Lexists(loc, name.c_str(), H5P_DEFAULT) > 0)
    check(H5Ldelete(loc, name.c_str(), H5P_DEFAULT), "cannot delete " + name);
}

void write_string_dataset(hid_t loc, const std::string& name, const std::string& value,
                          const std::string& units) {
  delete_if_exists(loc, name);
  Hid type = string_type(value.size());
  Hid space(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate");
  Hid ds(H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
         H5Dclose, "cannot create dataset " + name);
  std::string buf = value.empty() ? std::string(1, '\0') : value;
  check(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()),
        "cannot write dataset " + name);
  attr_string(ds, "units", units);
}

std::string read_string_attr(hid_t obj, const char* name) {
  Hid attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose, std::string("no attribute ") + name);
  Hid ftype(H5Aget_type(attr), H5Tclose, "H5Aget_type");
  if (H5Tget_class(ftype) != H5T_STRING) fail(std::string("attribute ") + name + " is no string");
  if (H5Tis_variable_str(ftype) > 0) {
    Hid mtype(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy");
    check(H5Tset_size(mtype, H5T_VARIABLE), "H5Tset_size");
    char* p = nullptr;
    check(H5Aread(attr, mtype, &p), std::string("cannot read attribute ") + name);
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  std::size_t size = H5Tget_size(ftype);
  std::string buf(size, '\0');
  check(H5Aread(attr, ftype, buf.data()), std::string("cannot read attribute ") + name);
  buf.resize(std::strlen(buf.c_str()));
  return buf;
}

std::string read_string_dataset(hid_t loc, const std::string& name) {
  Hid ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, "no dataset " + name);
  Hid ftype(H5Dget_type(ds), H5Tclose, "H5Dget_type");
  if (H5Tget_class(ftype) != H5T_STRING) fail("dataset " + name + " is no string");
  if (H5Tis_variable_str(ftype) > 0) {
    Hid mtype(H5Tcopy(H5T_C_S1), H5Tclose, "H5Tcopy");
    check(H5Tset_size(mtype, H5T_VARIABLE), "H5Tset_size");
    char* p = nullptr;
    check(H5Dread(ds, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, &p), "cannot read " + name);
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  std::size_t size = H5Tget_size(ftype);
  std::string buf(size, '\0');
  check(H5Dread(ds, ftype, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "cannot read " + name);
  buf.resize(std::strlen(buf.c_str()));
  return buf;
}

Hid open_file_ro(const std::string& path) {
  if (access(path.c_str(), R_OK) != 0) fail("cannot read " + path + ": " + std::strerror(errno));
  htri_t is = H5Fis_hdf5(path.c_str());
  if (is <= 0) fail(path + " is not an HDF5 file");
  Hid f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "cannot open " + path);
  if (H5Aexists(f, "format") <= 0 || read_string_attr(f, "format") != kFormat)
    fail(path + " is not a demd result file (no /format = \"demd-result\")");
  int version = read_attr_value<int32_t>(f, "format_version");
  if (version > kFormatVersion)
    fail(path + " has format_version " + std::to_string(version) + ", this build reads up to " +
         std::to_string(kFormatVersion));
  return f;
}

std::string frame_name(int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d", index);
  return buf;
}

namespace {

herr_t collect_link(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

}  // namespace

std::vector<std::string> list_links(hid_t group, bool creation_order) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  herr_t st = -1;
  if (creation_order)
    st = H5Literate(group, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, collect_link, &names);
  if (st < 0) {
    names.clear();
    idx = 0;
    check(H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_link, &names),
          "H5Literate");
  }
  return names;
}

std::vector<int> frame_numbers(hid_t file) {
  std::vector<int> out;
  if (H5Lexists(file, "frames", H5P_DEFAULT) <= 0) return out;
  Hid frames(H5Gopen2(file, "frames", H5P_DEFAULT), H5Gclose, "cannot open /frames");
  for (const std::string& n : list_links(frames, false)) {
    if (n.empty() || n.size() > 9 || !std::all_of(n.begin(), n.end(), ::isdigit)) continue;
    out.push_back(std::stoi(n));
  }
  std::sort(out.begin(), out.end());
  return out;
}

int resolve_frame(hid_t file, int frame_index, const std::string& path) {
  std::vector<int> nums = frame_numbers(file);
  if (nums.empty()) fail(path + " contains no frames");
  if (frame_index == -1) return nums.back();
  if (frame_index == -2) return nums.front();
  if (!std::binary_search(nums.begin(), nums.end(), frame_index))
    fail(path + " has no frame " + std::to_string(frame_index) + " (frames " +
         std::to_string(nums.front()) + ".." + std::to_string(nums.back()) + ")");
  return frame_index;
}

void set_err(std::string* err, const std::string& msg) {
  if (err) *err = msg;
}

}  // namespace api::h5
