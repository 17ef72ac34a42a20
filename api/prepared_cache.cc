// prepared_cache.cc: see prepared_cache.h.
#include "api/prepared_cache.h"

#include <sys/stat.h>
#include <utime.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <vector>

#include "api/engine_build.h"
#include "api/file_io.h"

namespace api {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kSuffix = ".ckpt";

double now_unix_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

const char* engine_build_id() { return kEngineBuildId; }

PreparedKey prepared_key(const std::string& scene, const json& preparation) {
  // nlohmann's dump sorts object keys: the text is canonical for equal JSON
  const json k = {{"engine", engine_build_id()}, {"scene", scene}, {"preparation", preparation}};
  PreparedKey out;
  out.text = k.dump();
  out.id = fnv1a_hex(out.text);
  return out;
}

PreparedCache::PreparedCache(std::string dir, std::uint64_t max_bytes)
    : dir_(std::move(dir)), max_bytes_(max_bytes) {}

std::string PreparedCache::path(const PreparedKey& k) const { return dir_ + "/" + k.id + kSuffix; }

bool PreparedCache::load(const PreparedKey& k, Checkpoint* c, json* info) const {
  const std::string p = path(k);
  Checkpoint got;
  if (!read_checkpoint(p, &got)) return false;
  const json& pr = got.meta.contains("prepared") ? got.meta["prepared"] : json();
  if (!pr.is_object() || pr.value("key", std::string()) != k.text) return false;
  if (pr.value("state_fnv1a", std::string()) != fnv1a_hex(got.state)) return false;
  ::utime(p.c_str(), nullptr);  // used now: the size limit removes the least recently used
  *info = pr;
  *c = std::move(got);
  return true;
}

std::string PreparedCache::store(const PreparedKey& k, Checkpoint c, const std::string& from_job) const {
  if (!make_dirs(dir_)) return "cannot create the folder " + dir_;
  c.meta["prepared"] = {{"key", k.text}, {"id", k.id}, {"from_job", from_job},
                        {"created_at", now_unix_s()}, {"state_fnv1a", fnv1a_hex(c.state)}};
  if (!write_atomic_shared(path(k), encode_checkpoint(c))) return "cannot write " + path(k);
  trim();
  return "";
}

void PreparedCache::trim() const {
  std::error_code ec;
  struct Entry {
    fs::path p;
    std::uint64_t bytes;
    fs::file_time_type used;
  };
  std::vector<Entry> entries;
  std::uint64_t total = 0;
  const auto stale = fs::file_time_type::clock::now() - std::chrono::hours(1);
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path p = it->path();
    const std::string name = p.filename().string();
    const auto t = fs::last_write_time(p, ec);
    if (ec) { ec.clear(); continue; }
    // a temporary file an hour old belongs to a writer that died before its rename
    if (name.find(".tmp-") != std::string::npos) {
      if (t < stale) fs::remove(p, ec);
      ec.clear();
      continue;
    }
    if (p.extension() != kSuffix) continue;
    const std::uint64_t b = fs::file_size(p, ec);
    if (ec) { ec.clear(); continue; }
    entries.push_back({p, b, t});
    total += b;
  }
  if (max_bytes_ == 0 || total <= max_bytes_) return;
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.used < b.used; });
  // the newest entry stays even when it alone passes the limit
  for (std::size_t i = 0; i + 1 < entries.size() && total > max_bytes_; ++i) {
    if (fs::remove(entries[i].p, ec)) total -= entries[i].bytes;
    ec.clear();
  }
}

}  // namespace api
