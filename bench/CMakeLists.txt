# Benchmarks: built with the project, never run by ctest.
add_executable(dem_bench_throughput ${CMAKE_CURRENT_SOURCE_DIR}/throughput.cc)
target_link_libraries(dem_bench_throughput PRIVATE dem_api)
demd_warnings(dem_bench_throughput)
add_subdirectory(stability)
add_executable(dem_bench_thread_cost ${CMAKE_CURRENT_SOURCE_DIR}/thread_cost.cc)
target_link_libraries(dem_bench_thread_cost PRIVATE OpenMP::OpenMP_CXX)
demd_warnings(dem_bench_thread_cost)
