# Benchmarks: built with the project, never run by ctest.
add_executable(dem_bench_throughput ${CMAKE_CURRENT_SOURCE_DIR}/throughput.cc)
target_link_libraries(dem_bench_throughput PRIVATE dem_core)
demd_warnings(dem_bench_throughput)
add_subdirectory(stability)
