# api/: job and result schema, JSON, validation, result files; the job runner shared by the CLI
# and the daemon.
find_package(nlohmann_json 3.11 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
file(GLOB API_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(NOT API_SOURCES)
  return()
endif()
add_library(dem_api STATIC ${API_SOURCES})
target_include_directories(dem_api PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(dem_api PUBLIC dem_core nlohmann_json::nlohmann_json ${HDF5_C_LIBRARIES} Threads::Threads)
demd_warnings(dem_api)
