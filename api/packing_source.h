// packing_source.h: which file a job's params.packing names, and whether the job may read it.
//
// A packing reference is one of
//   "upload:ID"   a packing uploaded to the daemon (POST /api/v1/packings; ID is 16 hex digits)
//   "job:ID"      the settled packing (first frame) of an earlier job's result file
//   a path        read as given by the CLI; in the daemon only a relative path inside the
//                 operator's import folder (demd --packing-dir), and only when one is set
// The daemon never reads a file a request names outside those places: a path is refused when it
// is absolute, has a ".." part, or resolves (through links) outside the import folder; a file
// that is not a regular file (FIFO, device, folder) or is larger than the cap is refused, and no
// message quotes the file's content.
#pragma once
#include <cstdint>
#include <string>

#include "api/packing_io.h"

namespace api {

struct PackingAccess {
  bool local_paths = true;    // a path is read as given (the CLI); false in the daemon
  std::string import_dir;     // daemon: folder that paths are relative to; empty: no paths
  std::string upload_dir;     // daemon: folder of uploaded packings (ID.csv); empty: none
  std::string jobs_dir;       // daemon: folder of job outputs (ID/result.h5); empty: none
  std::uint64_t max_bytes = std::uint64_t{64} << 20;  // largest packing CSV [bytes]

  // A daemon's access before its folders are set: no paths, no uploads, no jobs.
  static PackingAccess none() {
    PackingAccess a;
    a.local_paths = false;
    return a;
  }
};

// What to read, once a reference is resolved.
struct PackingSource {
  std::string path;            // the file
  bool result_file = false;    // a demd HDF5 result file (else a CSV)
  int frame = -1;              // result file: -1 last frame, -2 first frame
  PackingReadOptions read;     // how to read it
};

// True for 16 lower-case hex digits, the form of an upload's ID.
bool is_upload_id(const std::string& id);

// Resolves ref; "" on success, else a message that names ref and what is wrong, and how to give
// a packing instead. With check_file, the file must also exist and be a regular file within the
// cap (what submission checks before it accepts a job; the run reads it again either way).
std::string resolve_packing(const std::string& ref, const PackingAccess& access,
                            PackingSource* out, bool check_file = true);

// Resolves and reads: "" and *packing, or the message.
std::string load_packing(const std::string& ref, const PackingAccess& access, Packing* packing,
                         PackingSource* source = nullptr);

}  // namespace api
