// packing_io.h: grain packings (centres and radii) read from and written to CSV, or taken from a
// frame of a demd result file (result_file.h), e.g. to start a run from a settled packing.
#pragma once
#include <cstdint>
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
//
// How a file is read. The defaults suit a local user's own path (the CLI); a path that a request
// named (the daemon) is read with regular_only (no FIFO, device or final symbolic link: see
// read_regular_file in file_io.h) and without quote_content, so that no message shows a byte of
// the file.
struct PackingReadOptions {
  std::uint64_t max_bytes = std::uint64_t{1} << 30;  // a CSV larger than this is refused [bytes]
  bool regular_only = false;
  bool quote_content = true;  // messages quote the offending field or header line
};
bool read_packing_csv(const std::string& path, Packing* packing, std::string* err,
                      const PackingReadOptions& options = {});

// The same parser over text already in memory (an upload); `name` stands for the file in
// messages.
bool parse_packing_csv(std::string text, const std::string& name, Packing* packing,
                       std::string* err, bool quote_content = true);

// The grains of one frame of a demd result file: frame_index as read_frame() in result_file.h
// (-1 = last frame, -2 = first frame, otherwise the frame number). z is 0 (planar model).
bool read_packing_h5(const std::string& path, Packing* packing, std::string* err,
                     int frame_index = -1, const PackingReadOptions& options = {});

// Whichever of the two the path names: a demd result file (ending in .h5; its frame
// h5_frame_index, as read_packing_h5) or else a CSV (read_packing_csv).
bool is_result_file(const std::string& path);
bool read_packing(const std::string& path, Packing* packing, std::string* err, int h5_frame_index,
                  const PackingReadOptions& options = {});

// Writes "x,y,z,r" and one line per grain (shortest round-trip form, so reading it back gives the
// same doubles), atomically (path.tmp, fsync, rename). Fails on unequal lengths or bad values.
bool write_packing_csv(const std::string& path, const Packing& packing, std::string* err);
// The same text in memory (what `dem submit` uploads for a local result file).
bool packing_csv_text(const Packing& packing, std::string* text, std::string* err);

}  // namespace api
