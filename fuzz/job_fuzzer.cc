// job_fuzzer.cc: libFuzzer harness over the daemon's job intake (what POST /api/v1/jobs does
// before a job is stored): nlohmann::json::parse of arbitrary bytes, then api::validate_job,
// api::normalize_job and api::check_limits, and the problem+json body dump.
//
// Properties checked (abort = finding):
//   - nothing throws out of validate_job / normalize_job / check_limits for a parsed object;
//   - a job that validates normalises to a job that validates again, with the same
//     normalisation (normalize_job is idempotent) and no non-finite number anywhere;
//   - every error has a JSON pointer that starts with '/' (or is empty) and a non-empty message.
// Build: fuzz/build.sh (docs/stability.md); run: build-fuzz/job_fuzzer fuzz/corpus -max_len=4096
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "api/job_schema.h"

using nlohmann::json;

namespace {

[[noreturn]] void fail(const char* what, const std::string& detail) {
  std::fprintf(stderr, "job_fuzzer finding: %s: %s\n", what, detail.c_str());
  std::abort();
}

bool all_finite(const json& j, int depth = 0) {
  if (depth > 64) return true;
  if (j.is_number_float()) return std::isfinite(j.get<double>());
  if (j.is_structured())
    for (const auto& e : j) if (!all_finite(e, depth + 1)) return false;
  return true;
}

void check_errors(const std::vector<api::FieldError>& errs, const char* where) {
  for (const auto& e : errs) {
    if (!e.pointer.empty() && e.pointer[0] != '/') fail(where, "pointer " + e.pointer);
    if (e.message.empty()) fail(where, "empty message at " + e.pointer);
  }
  // the daemon's problem body: must serialise (strings from the input are echoed in messages)
  json a = json::array();
  for (const auto& e : errs) a.push_back({{"pointer", e.pointer}, {"message", e.message}});
  (void)a.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string body(reinterpret_cast<const char*>(data), size);
  json job = json::parse(body, nullptr, false);
  if (job.is_discarded()) {
    try {
      (void)json::parse(body);
    } catch (const json::exception&) {
    }
    return 0;
  }
  if (job.is_object()) job.erase("priority");  // the daemon's field (http_api.cc)
  std::vector<api::FieldError> errs;
  try {
    errs = api::validate_job(job);
  } catch (const std::exception& e) {
    fail("validate_job threw", e.what());
  }
  check_errors(errs, "validate_job");
  if (!errs.empty()) return 0;
  json n;
  try {
    n = api::normalize_job(job);
    check_errors(api::check_limits(n, api::JobLimits{}), "check_limits");
    check_errors(api::check_limits(n, api::JobLimits{10, 1000}), "check_limits");
  } catch (const std::exception& e) {
    fail("normalize_job/check_limits threw", e.what());
  }
  if (!all_finite(n)) fail("non-finite value in normalised job", n.dump());
  std::vector<api::FieldError> again;
  try {
    again = api::validate_job(n);
  } catch (const std::exception& e) {
    fail("validate_job(normalized) threw", e.what());
  }
  if (!again.empty()) fail("normalised job does not validate", again[0].pointer + ": " + again[0].message);
  if (api::normalize_job(n) != n) fail("normalize_job not idempotent", n.dump());
  return 0;
}
