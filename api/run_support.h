// run_support.h: small pieces shared by the run loop, its frame output and the scene drivers.
#pragma once
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace api {

using RunClock = std::chrono::steady_clock;

// JSON numbers must be finite: a non-finite value never reaches a file or a response.
inline double fin(double v) { return std::isfinite(v) ? v : 0.0; }

// Adds the wall time of its scope to `acc` [s] (the run's accounting of analysis and output).
struct ScopedTimer {
  explicit ScopedTimer(double& acc) : acc_(acc) {}
  ~ScopedTimer() { acc_ += std::chrono::duration<double>(RunClock::now() - t0_).count(); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;
  double& acc_;
  RunClock::time_point t0_ = RunClock::now();
};

// A frame's files could not be written (the output thread's tasks throw it; the job fails with
// its message).
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace api
