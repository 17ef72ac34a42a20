cmake_minimum_required(VERSION 3.20)
project(demd VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -g -DNDEBUG")

option(DEMD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# On by default: the layer's pair and integration loops are vectorised where the build machine
# has AVX2 or wider (core/simulation.cc, kVectorLoops); bench/isa_compare.sh measures the gain
# against the portable build. OFF gives a binary that runs on any x86-64 CPU.
option(DEMD_NATIVE "Tune for the build machine (-march=native)" ON)
if(DEMD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(DEMD_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)

function(demd_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wno-unknown-pragmas)
endfunction()

# core/: the DEM engine. Links no HTTP, JSON, HDF5 or SQLite.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/core/*.cc)
add_library(dem_core STATIC ${CORE_SOURCES})
target_include_directories(dem_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(dem_core PUBLIC OpenMP::OpenMP_CXX)
demd_warnings(dem_core)
# std::sqrt without the errno branch (the engine never reads errno; results are unchanged), and
# no fused multiply-add contraction: a vectorised loop and its scalar remainder must round alike,
# or a pair's force would depend on where a thread's range starts (Determinism.* tests)
target_compile_options(dem_core PRIVATE -fno-math-errno -ffp-contract=off)

if(EXISTS ${PROJECT_SOURCE_DIR}/api/CMakeLists.txt)
  add_subdirectory(api)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
endif()

enable_testing()
if(EXISTS ${PROJECT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
if(EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
