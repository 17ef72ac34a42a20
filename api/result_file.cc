// result_file.cc: HDF5 (C API) + XDMF 3 result writer and reader. Layout: docs/results.md.
#include "api/result_file.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include <nlohmann/json.hpp>

namespace api {
namespace {

constexpr const char* kFormat = "demd-result";
constexpr int kFormatVersion = 1;

// ---------------------------------------------------------------------------------------------
// HDF5 plumbing: one process-wide lock (the library keeps global state), error printing off
// while we hold it, RAII handles, errors as exceptions caught at the public boundary.

std::mutex& h5_mutex() {
  static std::mutex m;
  return m;
}

class H5Lock {
 public:
  H5Lock() : lock_(h5_mutex()) {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~H5Lock() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  H5Lock(const H5Lock&) = delete;
  H5Lock& operator=(const H5Lock&) = delete;

 private:
  std::lock_guard<std::mutex> lock_;
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void fail(const std::string& what) { throw Error(what); }

class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer closer, const std::string& what) : id_(id), closer_(closer) {
    if (id_ < 0) fail(what);
  }
  ~Hid() { reset(); }
  Hid(Hid&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Hid& operator=(Hid&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      closer_ = o.closer_;
      o.id_ = -1;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  void reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }  // NOLINT

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

void check(herr_t status, const std::string& what) {
  if (status < 0) fail(what);
}

template <typename T>
struct H5TypeOf;
template <>
struct H5TypeOf<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
  static const char* xdmf() { return "NumberType=\"Float\" Precision=\"8\""; }
};
template <>
struct H5TypeOf<uint32_t> {
  static hid_t mem() { return H5T_NATIVE_UINT32; }
  static hid_t file() { return H5T_STD_U32LE; }
  static const char* xdmf() { return "NumberType=\"UInt\" Precision=\"4\""; }
};
template <>
struct H5TypeOf<int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
  static const char* xdmf() { return "NumberType=\"Int\" Precision=\"4\""; }
};
template <>
struct H5TypeOf<uint8_t> {
  static hid_t mem() { return H5T_NATIVE_UINT8; }
  static hid_t file() { return H5T_STD_U8LE; }
  static const char* xdmf() { return "NumberType=\"UChar\" Precision=\"1\""; }
};
template <>
struct H5TypeOf<int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
  static const char* xdmf() { return "NumberType=\"Int\" Precision=\"8\""; }
};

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

template <typename T>
void attr_values(hid_t obj, const char* name, const T* values, hsize_t n) {
  if (H5Aexists(obj, name) > 0) check(H5Adelete(obj, name), std::string("H5Adelete ") + name);
  Hid space = n == 1 ? Hid(H5Screate(H5S_SCALAR), H5Sclose, "H5Screate")
                     : Hid(H5Screate_simple(1, &n, nullptr), H5Sclose, "H5Screate_simple");
  Hid attr(H5Acreate2(obj, name, H5TypeOf<T>::file(), space, H5P_DEFAULT, H5P_DEFAULT),
           H5Aclose, std::string("cannot create attribute ") + name);
  check(H5Awrite(attr, H5TypeOf<T>::mem(), values), std::string("cannot write attribute ") + name);
}

template <typename T>
void attr_value(hid_t obj, const char* name, T value) {
  attr_values<T>(obj, name, &value, 1);
}

Hid create_group(hid_t loc, const std::string& name, bool track_order = false) {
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

// An n-dimensional array (row-major, dims slowest first) with a "units" attribute. Larger
// arrays are chunked and deflate-compressed (with shuffle) when the filter is available.
template <typename T>
void write_array(hid_t loc, const std::string& name, const T* data,
                 const std::vector<hsize_t>& dims, const std::string& units) {
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  Hid space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose,
            "H5Screate_simple " + name);
  Hid dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "H5Pcreate");
  if (total >= 4096 && deflate_available()) {
    std::vector<hsize_t> chunk = dims;
    hsize_t row = 1;
    for (std::size_t k = 1; k < dims.size(); ++k) row *= dims[k];
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], 65536 / std::max<hsize_t>(1, row)));
    check(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), "H5Pset_chunk");
    check(H5Pset_shuffle(dcpl), "H5Pset_shuffle");
    check(H5Pset_deflate(dcpl, 1), "H5Pset_deflate");
  }
  Hid ds(H5Dcreate2(loc, name.c_str(), H5TypeOf<T>::file(), space, H5P_DEFAULT, dcpl,
                    H5P_DEFAULT),
         H5Dclose, "cannot create dataset " + name);
  if (total > 0)
    check(H5Dwrite(ds, H5TypeOf<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
          "cannot write dataset " + name);
  attr_string(ds, "units", units);
}

template <typename T>
void write_vector(hid_t loc, const std::string& name, const std::vector<T>& v,
                  const std::string& units) {
  write_array<T>(loc, name, v.data(), {static_cast<hsize_t>(v.size())}, units);
}

// --- reading ---------------------------------------------------------------------------------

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

template <typename T>
std::vector<T> read_attr_values(hid_t obj, const char* name) {
  Hid attr(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose, std::string("no attribute ") + name);
  Hid space(H5Aget_space(attr), H5Sclose, "H5Aget_space");
  hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) fail("H5Sget_simple_extent_npoints");
  std::vector<T> v(static_cast<std::size_t>(n));
  if (n > 0) check(H5Aread(attr, H5TypeOf<T>::mem(), v.data()), std::string("read ") + name);
  return v;
}

template <typename T>
T read_attr_value(hid_t obj, const char* name) {
  std::vector<T> v = read_attr_values<T>(obj, name);
  if (v.size() != 1) fail(std::string("attribute ") + name + " is not a scalar");
  return v[0];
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

template <typename T>
std::vector<T> read_array(hid_t loc, const std::string& name, std::vector<hsize_t>* dims_out) {
  Hid ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Dclose, "no dataset " + name);
  Hid space(H5Dget_space(ds), H5Sclose, "H5Dget_space");
  int rank = H5Sget_simple_extent_ndims(space);
  if (rank < 0) fail("H5Sget_simple_extent_ndims " + name);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  hsize_t total = 1;
  for (hsize_t d : dims) total *= d;
  std::vector<T> v(static_cast<std::size_t>(total));
  if (total > 0)
    check(H5Dread(ds, H5TypeOf<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
          "cannot read " + name);
  if (dims_out) *dims_out = dims;
  return v;
}

template <typename T>
std::vector<T> read_vector(hid_t loc, const std::string& name, std::size_t expect) {
  std::vector<hsize_t> dims;
  std::vector<T> v = read_array<T>(loc, name, &dims);
  if (dims.size() != 1 || v.size() != expect)
    fail("dataset " + name + " has " + std::to_string(v.size()) + " values, expected " +
         std::to_string(expect));
  return v;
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

herr_t collect_link(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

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

// --- misc ------------------------------------------------------------------------------------

std::string xml_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string fmt_double(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string base_name(const std::string& path) {
  std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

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

struct GridMeta {
  std::string name;
  int nx, ny;
  double origin[2], spacing[2];
};

struct FrameMeta {
  int index;
  double time, u_over_h;
  std::size_t n, nc;
  std::vector<GridMeta> grids;
};

}  // namespace

std::string xdmf_path_for(const std::string& path_h5) {
  std::size_t slash = path_h5.find_last_of('/');
  std::size_t dot = path_h5.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash) ||
      dot == (slash == std::string::npos ? 0 : slash + 1))
    return path_h5 + ".xdmf";
  return path_h5.substr(0, dot) + ".xdmf";
}

// =============================================================================================
// Writer

struct ResultWriter::Impl {
  std::string final_path, tmp_path, xdmf_final, xdmf_tmp;
  hid_t file = -1;
  std::string error;
  std::vector<FrameMeta> frames;
  bool open = false;
  bool have_job = false, have_summary = false, have_series = false;

  void record(const std::string& what) {
    if (error.empty()) error = what;
  }

  void close_h5() {
    if (file >= 0) {
      H5Fclose(file);
      file = -1;
    }
  }

  void abandon() {
    close_h5();
    if (!tmp_path.empty()) std::remove(tmp_path.c_str());
    if (!xdmf_tmp.empty()) std::remove(xdmf_tmp.c_str());
    open = false;
  }

  void frame(const dem::Frame& f, const FrameExtras& ex);
  std::string xdmf() const;
};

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

std::string ResultWriter::Impl::xdmf() const {
  const std::string h5 = xml_escape(base_name(final_path));
  std::vector<FrameMeta> sorted = frames;
  std::sort(sorted.begin(), sorted.end(),
            [](const FrameMeta& a, const FrameMeta& b) { return a.index < b.index; });
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
    << "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    << "<Xdmf xmlns:xi=\"http://www.w3.org/2001/XInclude\" Version=\"3.0\">\n"
    << "  <Domain>\n"
    << "    <Grid Name=\"frames\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  auto item = [&](const std::string& indent, const std::string& dims, const char* type,
                  const std::string& path) {
    o << indent << "<DataItem Dimensions=\"" << dims << "\" " << type
      << " Format=\"HDF\">" << h5 << ":" << xml_escape(path) << "</DataItem>\n";
  };
  for (const FrameMeta& m : sorted) {
    const std::string fp = "/frames/" + frame_name(m.index);
    const std::string n = std::to_string(m.n), nc = std::to_string(m.nc);
    o << "      <Grid Name=\"frame_" << frame_name(m.index)
      << "\" GridType=\"Collection\" CollectionType=\"Spatial\">\n"
      << "        <Time Value=\"" << fmt_double(m.time) << "\"/>\n"
      << "        <Information Name=\"u_over_h\" Value=\"" << fmt_double(m.u_over_h)
      << "\"/>\n";
    if (m.n > 0) {
      o << "        <Grid Name=\"grains\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
        << "\" NodesPerElement=\"1\">\n";
      item("            ", n, H5TypeOf<int32_t>::xdmf(), fp + "/grains/vertex");
      o << "          </Topology>\n"
        << "          <Geometry GeometryType=\"XYZ\">\n";
      item("            ", n + " 3", H5TypeOf<double>::xdmf(), fp + "/grains/position");
      o << "          </Geometry>\n";
      auto scalar = [&](const char* name, const char* type) {
        o << "          <Attribute Name=\"" << name
          << "\" AttributeType=\"Scalar\" Center=\"Node\">\n";
        item("            ", n, type, fp + "/grains/" + name);
        o << "          </Attribute>\n";
      };
      auto vector = [&](const char* name) {
        o << "          <Attribute Name=\"" << name
          << "\" AttributeType=\"Vector\" Center=\"Node\">\n";
        item("            ", n + " 3", H5TypeOf<double>::xdmf(), fp + "/grains/" + name);
        o << "          </Attribute>\n";
      };
      const char* dbl = H5TypeOf<double>::xdmf();
      scalar("omega_deg", dbl);
      scalar("r", dbl);
      scalar("vx", dbl);
      scalar("vy", dbl);
      scalar("dx", dbl);
      scalar("dy", dbl);
      scalar("id", H5TypeOf<uint32_t>::xdmf());
      scalar("chain_id", H5TypeOf<int32_t>::xdmf());
      vector("velocity");
      vector("displacement");
      o << "        </Grid>\n";
    }
    if (m.nc > 0) {
      o << "        <Grid Name=\"contacts\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"Polyline\" NumberOfElements=\"" << nc
        << "\" NodesPerElement=\"2\">\n";
      item("            ", nc + " 2", H5TypeOf<int32_t>::xdmf(), fp + "/contacts/ij");
      o << "          </Topology>\n"
        << "          <Geometry GeometryType=\"XYZ\">\n";
      item("            ", n + " 3", H5TypeOf<double>::xdmf(), fp + "/grains/position");
      o << "          </Geometry>\n";
      auto cell = [&](const char* name, const char* type) {
        o << "          <Attribute Name=\"" << name
          << "\" AttributeType=\"Scalar\" Center=\"Cell\">\n";
        item("            ", nc, type, fp + "/contacts/" + name);
        o << "          </Attribute>\n";
      };
      cell("fn", H5TypeOf<double>::xdmf());
      cell("fx", H5TypeOf<double>::xdmf());
      cell("fy", H5TypeOf<double>::xdmf());
      cell("strong", H5TypeOf<uint8_t>::xdmf());
      o << "          <Attribute Name=\"force\" AttributeType=\"Vector\" Center=\"Cell\">\n";
      item("            ", nc + " 3", H5TypeOf<double>::xdmf(), fp + "/contacts/force");
      o << "          </Attribute>\n"
        << "        </Grid>\n";
    }
    for (const GridMeta& g : m.grids) {
      // XDMF lists dimensions, origin and spacing slowest axis first: (y, x).
      o << "        <Grid Name=\"" << xml_escape(g.name) << "\" GridType=\"Uniform\">\n"
        << "          <Topology TopologyType=\"2DCoRectMesh\" Dimensions=\"" << g.ny << " "
        << g.nx << "\"/>\n"
        << "          <Geometry GeometryType=\"ORIGIN_DXDY\">\n"
        << "            <DataItem Name=\"Origin\" Dimensions=\"2\" NumberType=\"Float\" "
           "Precision=\"8\" Format=\"XML\">"
        << fmt_double(g.origin[1]) << " " << fmt_double(g.origin[0]) << "</DataItem>\n"
        << "            <DataItem Name=\"Spacing\" Dimensions=\"2\" NumberType=\"Float\" "
           "Precision=\"8\" Format=\"XML\">"
        << fmt_double(g.spacing[1]) << " " << fmt_double(g.spacing[0]) << "</DataItem>\n"
        << "          </Geometry>\n"
        << "          <Attribute Name=\"" << xml_escape(g.name)
        << "\" AttributeType=\"Scalar\" Center=\"Node\">\n";
      item("            ", std::to_string(g.ny) + " " + std::to_string(g.nx),
           H5TypeOf<double>::xdmf(), fp + "/grids/" + g.name);
      o << "          </Attribute>\n"
        << "        </Grid>\n";
    }
    o << "      </Grid>\n";
  }
  o << "    </Grid>\n"
    << "  </Domain>\n"
    << "</Xdmf>\n";
  return o.str();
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

// =============================================================================================
// Readers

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

static std::string read_root_string(const std::string& path, const char* name, std::string* err) {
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

std::string read_job_json(const std::string& path, std::string* err) {
  return read_root_string(path, "job", err);
}

std::string read_summary_json(const std::string& path, std::string* err) {
  return read_root_string(path, "summary", err);
}

}  // namespace api
