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

# The accuracy presets' measured errors (GET /api/v1/scenes) come from the benchmark's published
# tables, embedded at configure time: docs/benchmarks_accuracy_summary.csv (bench/accuracy/run_sweep.sh,
# errors against the reference) and docs/benchmarks_accuracy_limit.csv (bench/accuracy/limit.py,
# errors against the quasi-static limit). Editing either reconfigures.
set(DEMD_ACCURACY_SUMMARY ${PROJECT_SOURCE_DIR}/docs/benchmarks_accuracy_summary.csv)
set(DEMD_ACCURACY_LIMIT ${PROJECT_SOURCE_DIR}/docs/benchmarks_accuracy_limit.csv)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DEMD_ACCURACY_SUMMARY} ${DEMD_ACCURACY_LIMIT})
file(READ ${DEMD_ACCURACY_SUMMARY} DEMD_ACCURACY_SUMMARY_CSV)
file(READ ${DEMD_ACCURACY_LIMIT} DEMD_ACCURACY_LIMIT_CSV)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/accuracy_tables.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/api/accuracy_tables.h @ONLY)
target_include_directories(dem_api PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
