// scene_params_test.cc: the engine's numerics and material from a job (api/scene_params.cc).
#include "api/scene_params.h"

#include <gtest/gtest.h>

#include "api/job_schema.h"

namespace {

TEST(SceneParams, NumericsFromAJobLeaveTheOrientationsOut) {
  // every scene's job: the fields are taken as given, and the 3D orientations, which no output
  // of a job reads, are not integrated (Numerics::orientations)
  for (const char* scene : {"triaxial", "earth_pressure", "box_settle"}) {
    nlohmann::json job = api::default_job(scene);
    job["numerics"]["damping"] = 0.25;
    job["numerics"]["rolling"] = false;
    job["numerics"]["rolling_law"] = "total";
    const dem::Numerics n = api::numerics_from(job["numerics"]);
    EXPECT_EQ(n.damping, 0.25) << scene;
    EXPECT_FALSE(n.rolling) << scene;
    EXPECT_EQ(n.rolling_law, dem::RollingLaw::kTotal) << scene;
    EXPECT_FALSE(n.orientations) << scene;
    EXPECT_TRUE(dem::Numerics{}.orientations);  // the engine's default tracks them
  }
}

}  // namespace
