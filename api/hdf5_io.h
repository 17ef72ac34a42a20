// hdf5_io.h: the HDF5 (C API) plumbing of the result files, shared by their writer
// (result_writer.cc) and reader (result_reader.cc): one process-wide lock, RAII handles, the
// element types, and typed reads and writes of attributes and datasets. Errors are thrown as
// h5::Error and caught at the public boundary (result_file.h), which never throws.
#pragma once
#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace api::h5 {

constexpr const char* kFormat = "demd-result";
constexpr int kFormatVersion = 1;

// HDF5 plumbing: one process-wide lock (the library keeps global state), error printing off
// while we hold it, RAII handles, errors as exceptions caught at the public boundary.

std::mutex& h5_mutex();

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

[[noreturn]] void fail(const std::string& what);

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

void check(herr_t status, const std::string& what);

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

bool deflate_available();

Hid string_type(std::size_t len);

void attr_string(hid_t obj, const char* name, const std::string& value);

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

Hid create_group(hid_t loc, const std::string& name, bool track_order = false);

void delete_if_exists(hid_t loc, const std::string& name);

void write_string_dataset(hid_t loc, const std::string& name, const std::string& value,
                          const std::string& units);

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

std::string read_string_attr(hid_t obj, const char* name);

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

std::string read_string_dataset(hid_t loc, const std::string& name);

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

// opens a demd result file for reading; fails if it is none or of a later format version
Hid open_file_ro(const std::string& path);

// NNNNNN: a frame's group name under /frames
std::string frame_name(int index);

// the names of a group's links, in creation order where the group tracks it, else by name
std::vector<std::string> list_links(hid_t group, bool creation_order);

std::vector<int> frame_numbers(hid_t file);

// frame_index, or the last (-1) or first (-2) frame of the file; fails if it has none
int resolve_frame(hid_t file, int frame_index, const std::string& path);

// *err = msg where err is not null
void set_err(std::string* err, const std::string& msg);

}  // namespace api::h5
