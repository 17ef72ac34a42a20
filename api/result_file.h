// result_file.h: the result of one run as one HDF5 file (result.h5) plus an XDMF 3 file beside
// it (result.xdmf, same stem) that lets ParaView open the frames (grains, contact network, grid
// fields) as a time series. The layout is documented in docs/results.md; the reader functions at
// the end are used by the tests and by packing import (packing_io.h).
//
// Both files are written atomically: the HDF5 file is built under "<path>.tmp" and renamed into
// place by close() after it is closed and fsync'ed; the XDMF file is written the same way. A
// crash (or an error, or a writer destroyed without close()) never leaves a half-written file
// where a good one was; the temporary files are removed on failure.
//
// Thread-compatible: one ResultWriter per thread; all HDF5 calls of this module (and of
// packing_io) are serialised by one internal mutex, so any number of writers may run at once.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/frame.h"

namespace api {

// Time series, column-major: columns[k] holds the values of names[k] (units[k]); all columns
// have the same length. Names must be non-empty, unique and contain no '/'.
struct ResultSeries {
  std::vector<std::string> names, units;
  std::vector<std::vector<double>> columns;
};

// A scalar field sampled on a regular lattice of nx x ny points (the window centres of
// core/analysis_grid.h: copy dem::Grid's origin_x/y, spacing_x/y, values). values is row-major,
// ny rows of nx: values[k * nx + i] is the value at the point
// (origin[0] + i*spacing[0], origin[1] + k*spacing[1]); origin is the first sample point, not a
// corner. Stored as an (ny x nx) dataset; in XDMF a node-centred 2DCoRectMesh.
struct GridField {
  std::string name, units;
  int nx = 0, ny = 0;
  double origin[2] = {0, 0}, spacing[2] = {0, 0};
  std::vector<double> values;
};

// Per-frame analysis results written beside the frame's grains and contacts.
struct FrameExtras {
  std::vector<GridField> grids;          // e.g. "rotation" [deg], "void_ratio" [-]
  std::vector<uint8_t> contact_strong;   // per contact, 1 when fn > mean fn; empty = computed
  std::vector<int32_t> chain_id;         // per grain, force-chain id, -1 none; empty = all -1
  std::string vortices_json;             // [{"x","y","diameter","sense"}, ...]; empty = "[]"
  std::string shear_json;                // shear zones (JSON); empty = "[]"
};

class ResultWriter {
 public:
  ResultWriter();
  ~ResultWriter();  // without a successful close(): removes the temporary files
  ResultWriter(const ResultWriter&) = delete;
  ResultWriter& operator=(const ResultWriter&) = delete;

  // Creates "<path_h5>.tmp" (the directory must exist). Fails when already open.
  bool open(const std::string& path_h5, std::string* err);

  // The write_* calls never throw. A failure (bad sizes, duplicate frame number, I/O error) is
  // remembered: later writes are ignored and close() fails with the first error (see error()).
  void write_job(const std::string& job_json);          // /job (a second call replaces it)
  void write_frame(const dem::Frame& frame, const FrameExtras& extras);  // /frames/NNNNNN
  void write_series(const ResultSeries& series);        // /series/<name> (replaces all)
  void write_summary(const std::string& summary_json);  // /summary (a second call replaces it)

  // Closes and fsyncs the HDF5 file, writes the XDMF file, renames both into place. On failure
  // the temporary files are removed and any previous files at the final names are left as they
  // were. Safe to call once; a second call returns false.
  bool close(std::string* err);

  bool ok() const;                  // no failure so far
  const std::string& error() const; // the first failure, empty when ok()
  bool is_open() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The XDMF path written beside a result file: same directory and stem, extension ".xdmf".
std::string xdmf_path_for(const std::string& path_h5);

// Readers. All return false (or an empty string) with a message in *err on failure; err may be
// null.
bool read_result_series(const std::string& path, ResultSeries* series, std::string* err);
// frame_index: the frame number (the NNNNNN of /frames/NNNNNN); -1 = the last frame (highest
// number), -2 = the first frame (lowest number).
bool read_frame(const std::string& path, int frame_index, dem::Frame* frame, std::string* err);
// The frame numbers present in the file, ascending.
bool read_frame_indices(const std::string& path, std::vector<int>* indices, std::string* err);
// The per-frame extras (grids, strong flags, chain ids, vortices, shear zones) of one frame.
bool read_frame_extras(const std::string& path, int frame_index, FrameExtras* extras,
                       std::string* err);
std::string read_job_json(const std::string& path, std::string* err = nullptr);
std::string read_summary_json(const std::string& path, std::string* err = nullptr);

}  // namespace api
