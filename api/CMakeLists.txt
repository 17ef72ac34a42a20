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
# errors against the reference; docs/benchmarks_accuracy_summary_2mm.csv the same at d50 = 2 mm,
# bench/accuracy/publish.sh --d50-2mm) and docs/benchmarks_accuracy_joint_limit.csv
# (bench/accuracy/joint_limit.py: the quasi-static limit of each packing from the local damping's
# and the dashpot's ladders at once, and the errors against it). Editing either reconfigures.
set(DEMD_ACCURACY_SUMMARY ${PROJECT_SOURCE_DIR}/docs/benchmarks_accuracy_summary.csv)
set(DEMD_ACCURACY_SUMMARY_2MM ${PROJECT_SOURCE_DIR}/docs/benchmarks_accuracy_summary_2mm.csv)
set(DEMD_ACCURACY_LIMIT ${PROJECT_SOURCE_DIR}/docs/benchmarks_accuracy_joint_limit.csv)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DEMD_ACCURACY_SUMMARY}
             ${DEMD_ACCURACY_SUMMARY_2MM} ${DEMD_ACCURACY_LIMIT})
file(READ ${DEMD_ACCURACY_SUMMARY} DEMD_ACCURACY_SUMMARY_CSV)
file(READ ${DEMD_ACCURACY_SUMMARY_2MM} DEMD_ACCURACY_SUMMARY_2MM_CSV)
file(READ ${DEMD_ACCURACY_LIMIT} DEMD_ACCURACY_LIMIT_CSV)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/accuracy_tables.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/api/accuracy_tables.h @ONLY)
# PUBLIC: the tests read the embedded tables too
target_include_directories(dem_api PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)

# The engine's build id (api/prepared_cache.h): a settled packing is reused only by the build
# that made it, since a change to the step, the settling, the state's layout, the compiler or its
# flags (-march=native: the build machine's instruction set) may change the state's bits. The id
# hashes those sources' contents and the compiler, its flags and, for a native build, the CPU's
# feature flags; editing one of the sources reconfigures.
file(GLOB DEMD_ENGINE_SOURCES ${PROJECT_SOURCE_DIR}/core/*.h ${PROJECT_SOURCE_DIR}/core/*.cc
     ${PROJECT_SOURCE_DIR}/api/scene_*.cc ${PROJECT_SOURCE_DIR}/api/scene_*.h
     ${PROJECT_SOURCE_DIR}/api/run_loop.* ${PROJECT_SOURCE_DIR}/api/checkpoint.*
     ${PROJECT_SOURCE_DIR}/api/packing_io.*)
list(SORT DEMD_ENGINE_SOURCES)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DEMD_ENGINE_SOURCES})
string(TOUPPER "${CMAKE_BUILD_TYPE}" _demd_bt)
set(_demd_engine "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_demd_bt}} native=${DEMD_NATIVE} ${CMAKE_SYSTEM_PROCESSOR}")
if(DEMD_NATIVE AND EXISTS /proc/cpuinfo)
  file(STRINGS /proc/cpuinfo _demd_cpu_flags REGEX "^flags" LIMIT_COUNT 1)
  string(APPEND _demd_engine " ${_demd_cpu_flags}")
endif()
foreach(_f ${DEMD_ENGINE_SOURCES})
  file(SHA256 ${_f} _h)
  string(APPEND _demd_engine " ${_h}")
endforeach()
string(SHA256 _demd_engine_hash "${_demd_engine}")
string(SUBSTRING ${_demd_engine_hash} 0 16 DEMD_ENGINE_BUILD_ID)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/engine_build.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/api/engine_build.h @ONLY)
