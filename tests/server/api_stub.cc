// Development stand-in for api/job_schema.h and api/job_runner.h, linked only when the build
// sets -DDEMD_SERVER_API_STUB=ON (while the real api/ implementation is not available). It
// accepts {"scene": "box_settle", "params": {"count": N}} and runs a fake job of N * 4 ms.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "api/job_runner.h"
#include "api/job_schema.h"

namespace api {
namespace fs = std::filesystem;
using nlohmann::json;

std::vector<FieldError> validate_job(const json& job) {
  std::vector<FieldError> e;
  if (!job.is_object()) return {{"", "a job must be an object"}};
  for (auto it = job.begin(); it != job.end(); ++it) {
    if (it.key() != "version" && it.key() != "scene" && it.key() != "params" &&
        it.key() != "numerics" && it.key() != "output" && it.key() != "name" && it.key() != "tags") {
      e.push_back({"/" + it.key(), "unknown field"});
    }
  }
  if (!job.contains("scene") || !job["scene"].is_string() || job["scene"] != "box_settle") {
    e.push_back({"/scene", "scene must be one of: box_settle"});
  }
  if (job.contains("params")) {
    const json& p = job["params"];
    if (!p.is_object()) {
      e.push_back({"/params", "must be an object"});
    } else if (p.contains("count") &&
               (!p["count"].is_number_integer() || p["count"].get<long long>() < 1 ||
                p["count"].get<long long>() > 10000000)) {
      e.push_back({"/params/count", "an integer from 1 to 10000000"});
    }
  }
  return e;
}

json normalize_job(const json& job) {
  json j = job;
  j["version"] = 1;
  if (!j.contains("params")) j["params"] = json::object();
  if (!j["params"].contains("count")) j["params"]["count"] = 50;
  if (!j.contains("numerics")) j["numerics"] = json::object();
  if (!j.contains("output")) j["output"] = json::object();
  return j;
}

json scenes_catalog() {
  return {{"scenes", json::array({{{"name", "box_settle"},
                                    {"description", "stub"},
                                    {"defaults", {{"count", 50}}},
                                    {"presets", json::object()}}})},
          {"schema", json::object()}};
}

json job_json_schema() { return {{"type", "object"}, {"required", {"scene"}}}; }

json default_job(const std::string& scene) {
  if (scene != "box_settle") throw std::runtime_error("unknown scene " + scene);
  return normalize_job({{"scene", scene}});
}

std::vector<FieldError> check_limits(const json& j, const JobLimits& lim) {
  if (j["params"]["count"].get<long long>() > lim.max_particles) {
    return {{"/params/count", "more particles than this daemon allows (" +
                                  std::to_string(lim.max_particles) + ")"}};
  }
  return {};
}

static void write(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  fs::path tmp = p;
  tmp += ".tmp";
  std::ofstream(tmp) << s;
  fs::rename(tmp, p);
}

RunResult run_job(const json& job, const RunOptions& o, const RunCallbacks& cb) {
  fs::path dir = o.out_dir;
  fs::create_directories(dir);
  long long n = job["params"]["count"].get<long long>();
  int steps = 10;
  auto per = std::chrono::milliseconds(std::max<long long>(1, n * 4 / steps));
  json index = json::array();
  json rows = json::array();
  for (int s = 1; s <= steps; ++s) {
    std::this_thread::sleep_for(per);
    if (o.cancel && *o.cancel) return {RunResult::Status::kCancelled, "", nullptr};
    json p{{"phase", "run"}, {"progress", s / double(steps)}, {"step", s}, {"u_over_h", s * 0.01},
           {"K", 1.0 / s}, {"contacts", 3 * n}, {"eta_s", (steps - s) * per.count() / 1000.0},
           {"particle_steps_per_s", n * 1000.0 / per.count()}};
    if (cb.on_progress) cb.on_progress(p);
    rows.push_back({s, s * 0.01, 1.0 / s});
    if (s % 5 == 0) {
      char num[16];
      std::snprintf(num, sizeof num, "%06d", s / 5);
      for (const char* f : {"rotation", "void_ratio", "particles", "contacts"}) {
        write(dir / "frames" / num / (std::string(f) + ".json"), json{{"frame", s / 5}}.dump());
      }
      index.push_back({{"frame", s / 5}, {"u_over_h", s * 0.01}, {"step", s}, {"time", s}});
      write(dir / "frames" / "index.json", index.dump());
      if (cb.on_frame) cb.on_frame({{"frame", s / 5}, {"u_over_h", s * 0.01},
                                    {"fields", {"rotation", "void_ratio", "particles", "contacts"}}});
    }
  }
  write(dir / "series.json", json{{"columns", {"step", "u_over_h", "K"}}, {"rows", rows}}.dump());
  json summary{{"steps", steps}, {"particles", n}, {"wall_s", 0.1}, {"particle_steps_per_s", 1}};
  write(dir / "summary.json", summary.dump());
  write(dir / "result.h5", "HDF5-stub");
  write(dir / "result.xdmf", "<Xdmf/>");
  return {RunResult::Status::kSucceeded, "", summary};
}

}  // namespace api
