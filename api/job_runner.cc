// job_runner.cc: JSON job -> its scene's driver (scene_driver.h) -> the run loop (run_loop.h).
#include "api/job_runner.h"

#include <exception>

#include "api/job_schema.h"
#include "api/run_loop.h"
#include "api/scene_driver.h"

namespace api {

RunResult run_job(const nlohmann::json& job, const RunOptions& options,
                  const RunCallbacks& callbacks) {
  try {
    const auto errs = validate_job(job);
    if (!errs.empty()) {
      RunResult r;
      r.error = "invalid job: " + errs.front().pointer + " " + errs.front().message;
      return r;
    }
    nlohmann::json normal = normalize_job(job);
    std::unique_ptr<SceneDriver> driver = make_scene_driver(normal["scene"].get<std::string>());
    if (!driver) {
      RunResult r;
      r.error = "invalid job: /scene has no driver";
      return r;
    }
    RunLoop loop(std::move(normal), options, callbacks, std::move(driver));
    return loop.run();
  } catch (const std::exception& e) {
    RunResult r;
    r.error = std::string("internal error: ") + e.what();
    return r;
  }
}

}  // namespace api
