// state_io.h: exact binary (de)serialisation of a State for checkpoints. No files here: the
// caller writes the bytes where it wants (the runner writes them atomically).
#pragma once
#include <string>

#include "core/state.h"

namespace dem {

std::string serialize_state(const State& s);
// Returns false (and leaves s unspecified) when the bytes are not a state of this version.
bool deserialize_state(const std::string& bytes, State& s);

}  // namespace dem
