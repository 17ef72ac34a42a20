// scene_drivers.cc: the table of scene drivers by scene name.
#include <utility>

#include "api/scene_driver.h"

namespace api {

std::unique_ptr<SceneDriver> make_earth_pressure_driver();  // scene_earth_pressure_driver.cc
std::unique_ptr<SceneDriver> make_box_settle_driver();      // scene_box_settle_driver.cc
std::unique_ptr<SceneDriver> make_triaxial_driver();        // scene_element_test_driver.cc
std::unique_ptr<SceneDriver> make_biaxial_driver();         // scene_element_test_driver.cc

std::unique_ptr<SceneDriver> make_scene_driver(const std::string& scene) {
  using Factory = std::unique_ptr<SceneDriver> (*)();
  static const std::pair<const char*, Factory> kDrivers[] = {
      {"earth_pressure", make_earth_pressure_driver},
      {"box_settle", make_box_settle_driver},
      {"triaxial", make_triaxial_driver},
      {"biaxial", make_biaxial_driver},
  };
  for (const auto& [name, make] : kDrivers)
    if (scene == name) return make();
  return nullptr;
}

}  // namespace api
