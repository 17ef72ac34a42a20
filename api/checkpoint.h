// checkpoint.h: the file a run resumes from (out_dir/checkpoint.bin).
//
// Layout: five uint64 sizes (the meta JSON's bytes, the engine state's bytes, then the lengths
// of the three baseline arrays), the meta JSON (the run loop's and the scene's counters), the
// engine state (core/state_io.h), then the frame baseline's three arrays of doubles.
#pragma once
#include <string>

#include <nlohmann/json.hpp>

#include "api/frame_output.h"

namespace api {

struct Checkpoint {
  nlohmann::json meta = nlohmann::json::object();
  std::string state;      // dem::serialize_state
  FrameBaseline baseline;  // rotation reference [rad] and the previous frame's positions [m]
};

// The file's bytes, and back; decode is false when they are short or the meta is not JSON.
std::string encode_checkpoint(const Checkpoint& c);
bool decode_checkpoint(const std::string& bytes, Checkpoint* c);

// Writes the checkpoint atomically (file_io.h); false if it could not be written.
bool write_checkpoint(const std::string& path, const Checkpoint& c);
// Reads one back; false if the file is missing, short, or its meta is not JSON.
bool read_checkpoint(const std::string& path, Checkpoint* c);

}  // namespace api
