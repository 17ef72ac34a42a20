// result_writer_impl.h: the state of a ResultWriter (result_file.h), shared by the writer
// (result_writer.cc) and its XDMF text (result_xdmf.cc).
#pragma once
#include <hdf5.h>

#include <cstddef>
#include <string>
#include <vector>

#include "api/result_file.h"

namespace api {

// what the XDMF file needs of each frame written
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

}  // namespace api
