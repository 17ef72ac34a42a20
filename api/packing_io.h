// packing_io.h: grain packings (centres and radii) read from and written to CSV, or taken from a
// frame of a demd result file (result_file.h), e.g. to start a run from a settled packing.
#pragma once
#include <string>
#include <vector>

namespace api {

// One grain per index; all four vectors have the same length. Metres.
struct Packing {
  std::vector<double> x, y, z, r;
  std::size_t size() const { return x.size(); }
};

// CSV with a header line naming exactly the columns x, y, z, r (any order, each once, names
// case-sensitive, whitespace around names and values ignored), then one grain per line: four
// finite numbers, r > 0, in metres. Blank lines and lines starting with '#' are skipped; a UTF-8
// byte-order mark and CRLF line ends are accepted. On failure returns false with a message in
// *err (may be null) naming the file, the 1-based line number and what is wrong (empty file,
// missing/unknown/duplicate column, wrong number of fields, non-numeric or non-finite value,
// radius <= 0, a repeated header line, no grains). Never throws.
bool read_packing_csv(const std::string& path, Packing* packing, std::string* err);

// The grains of one frame of a demd result file: frame_index as read_frame() in result_file.h
// (-1 = last frame, -2 = first frame, otherwise the frame number). z is 0 (planar model).
bool read_packing_h5(const std::string& path, Packing* packing, std::string* err,
                     int frame_index = -1);

// Whichever of the two the path names: a demd result file (ending in .h5; its frame
// h5_frame_index, as read_packing_h5) or else a CSV (read_packing_csv).
bool is_result_file(const std::string& path);
bool read_packing(const std::string& path, Packing* packing, std::string* err, int h5_frame_index);

// Writes "x,y,z,r" and one line per grain (shortest round-trip form, so reading it back gives the
// same doubles), atomically (path.tmp, fsync, rename). Fails on unequal lengths or bad values.
bool write_packing_csv(const std::string& path, const Packing& packing, std::string* err);

}  // namespace api
