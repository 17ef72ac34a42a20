// prepared_cache.h: the cache of prepared states: the state at the end of a scene's preparation
// phases (the earth-pressure scene's settled packing), kept so that a job that differs from an
// earlier one only in what happens afterwards (the wall's speed, its loading, the output) starts
// where that job's preparation ended instead of settling again. A reused state is the very state
// the job would have reached itself: the job's results are bitwise those of a run that settles.
//
// Key: what determines the prepared state, as canonical JSON text:
//   {"engine": the build's engine id (engine_build.h), "scene": name,
//    "preparation": the scene driver's preparation_key(job)}
// and its id, the 16-hex FNV-1a hash of that text. An entry is used only when its stored text
// equals the key's text, so a hash collision can never hand a job the wrong packing.
//
// Entry: DIR/ID.ckpt, a checkpoint (checkpoint.h) whose meta carries "prepared":
//   {"key": text, "id": ID, "from_job": who prepared it, "created_at": unix s,
//    "state_fnv1a": hash of the engine state's bytes}.
// It is written to a unique temporary name in DIR, flushed to disk and renamed into place: a
// reader finds a whole entry or none, whatever crashes. Two jobs that prepare the same state at
// once both write whole entries and the later rename wins; their states are bitwise equal. An
// entry that does not read back whole (short, bad meta, a state that does not match its hash)
// is ignored and replaced by the next job that prepares it. The folder is kept under a size:
// after a store the least recently used entries go.
//
// Threads: any number of threads and processes may use one folder at once.
#pragma once
#include <cstdint>
#include <string>
#include <nlohmann/json.hpp>

#include "api/checkpoint.h"

namespace api {

struct PreparedKey {
  std::string id;    // 16 hex characters
  std::string text;  // the canonical JSON that determines the state
};

// The key of a scene's preparation (`preparation`: SceneDriver::preparation_key).
PreparedKey prepared_key(const std::string& scene, const nlohmann::json& preparation);

// The id of this build's engine: a hash of the sources that step and settle a state and of the
// compiler and flags that built them (api/CMakeLists.txt); a change to any of them gives new keys.
const char* engine_build_id();

class PreparedCache {
 public:
  // `max_bytes`: the folder's size kept after a store (0: no limit).
  explicit PreparedCache(std::string dir, std::uint64_t max_bytes = 0);

  const std::string& dir() const { return dir_; }
  std::string path(const PreparedKey& k) const;

  // The entry of `k` when there is a whole one: *c holds it, *info its "prepared" block. Marks
  // it used (its modification time) for the size limit.
  bool load(const PreparedKey& k, Checkpoint* c, nlohmann::json* info) const;

  // Stores `c` as the entry of `k`, prepared by `from_job`; "" or why it could not.
  std::string store(const PreparedKey& k, Checkpoint c, const std::string& from_job) const;

 private:
  void trim() const;  // the size limit: least recently used entries first
  std::string dir_;
  std::uint64_t max_bytes_;
};

}  // namespace api
