// packing_source.cc: see packing_source.h.
#include "api/packing_source.h"

#include <filesystem>
#include <system_error>

#include "api/file_io.h"

namespace api {

namespace fs = std::filesystem;

bool is_upload_id(const std::string& id) {
  if (id.size() != 16) return false;
  for (char c : id)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

namespace {

// Job ids are short lower-case letters and digits (job_queue.cc's random_job_id); anything else
// cannot name a job folder.
bool is_job_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'z'))) return false;
  return true;
}

const char* kHowToGive =
    "; give \"upload:ID\" for a packing uploaded with POST /api/v1/packings (dem submit uploads "
    "a local file itself), \"job:ID\" for an earlier job's settled packing, or a path inside "
    "this daemon's --packing-dir";

// p lies inside (or is) dir; both canonical.
bool inside(const fs::path& p, const fs::path& dir) {
  auto d = dir.begin(), q = p.begin();
  for (; d != dir.end(); ++d, ++q) {
    if (q == p.end() || *d != *q) return false;
  }
  return true;
}

}  // namespace

std::string resolve_packing(const std::string& ref, const PackingAccess& a, PackingSource* out,
                            bool check_file) {
  PackingSource s;
  s.read.max_bytes = a.max_bytes;
  const std::string shown = "\"" + (ref.size() > 80 ? ref.substr(0, 80) + "..." : ref) + "\"";
  if (ref.find('\0') != std::string::npos) return "packing " + shown + ": contains a NUL byte";
  if (ref.rfind("upload:", 0) == 0) {
    const std::string id = ref.substr(7);
    if (a.upload_dir.empty()) return "packing " + shown + ": uploads are a daemon's; the CLI reads a path";
    if (!is_upload_id(id)) return "packing " + shown + ": an upload's ID is 16 hex digits";
    s.path = (fs::path(a.upload_dir) / (id + ".csv")).string();
    s.read.regular_only = true;
    s.read.quote_content = true;  // the uploader's own content
    if (check_file && !check_regular_file(s.path, a.max_bytes, nullptr))
      return "packing " + shown + ": no such upload on this daemon" + kHowToGive;
  } else if (ref.rfind("job:", 0) == 0) {
    const std::string id = ref.substr(4);
    if (a.jobs_dir.empty()) return "packing " + shown + ": \"job:ID\" names a daemon's job; the CLI reads a path";
    if (!is_job_id(id)) return "packing " + shown + ": not a job id";
    s.path = (fs::path(a.jobs_dir) / id / "result.h5").string();
    s.result_file = true;
    s.frame = -2;  // the settled packing
    s.read.regular_only = true;
    s.read.quote_content = false;
    if (check_file && !check_regular_file(s.path, UINT64_MAX, nullptr))
      return "packing " + shown + ": job " + id + " has no result file on this daemon (it has not "
             "succeeded, or its files were deleted)";
  } else if (a.local_paths) {
    s.path = ref;
    s.result_file = is_result_file(ref);
    s.frame = -1;  // a result file gives the body where that run ended
  } else {
    if (a.import_dir.empty())
      return "packing " + shown + ": this daemon reads no packing files by path" + kHowToGive;
    const fs::path rel(ref);
    if (rel.empty() || rel.is_absolute())
      return "packing " + shown + ": a path must be relative to the daemon's --packing-dir" + kHowToGive;
    for (const auto& part : rel)
      if (part == "..") return "packing " + shown + ": a path may not have \"..\" parts" + kHowToGive;
    std::error_code ec;
    const fs::path dir = fs::canonical(a.import_dir, ec);
    if (ec) return "packing " + shown + ": the daemon's --packing-dir cannot be read";
    // canonical resolves every link: a link inside the folder that points out of it is refused
    const fs::path full = fs::weakly_canonical(dir / rel, ec);
    if (ec || !inside(full, dir) || full == dir)
      return "packing " + shown + ": not a file inside the daemon's --packing-dir" + kHowToGive;
    s.path = full.string();
    s.result_file = is_result_file(s.path);
    s.frame = -1;
    s.read.regular_only = true;
    s.read.quote_content = false;
    if (check_file) {
      std::string why;
      if (!check_regular_file(s.path, s.result_file ? UINT64_MAX : a.max_bytes, &why))
        return "packing " + shown + why.substr(s.path.size());  // ": <why>", without the real path
    }
  }
  if (out) *out = s;
  return "";
}

std::string load_packing(const std::string& ref, const PackingAccess& access, Packing* packing,
                         PackingSource* source) {
  PackingSource s;
  std::string err = resolve_packing(ref, access, &s, /*check_file=*/false);
  if (!err.empty()) return err;
  if (source) *source = s;
  if (read_packing(s.path, packing, &err, s.frame, s.read)) return "";
  if (access.local_paths && s.path == ref) return err;
  // a daemon's message names the reference, not the file's place on the server
  if (err.compare(0, s.path.size(), s.path) == 0) err = err.substr(s.path.size());
  return "packing \"" + ref + "\"" + err;
}

}  // namespace api
