# Stress suite of the stability guard and validation (docs/stability.md): built with the project,
# never run by ctest (the quick subset lives in tests/core/stability_test.cc).
add_executable(dem_bench_stability ${CMAKE_CURRENT_SOURCE_DIR}/stability.cc)
if(TARGET dem_api)
  target_link_libraries(dem_bench_stability PRIVATE dem_api)
  target_compile_definitions(dem_bench_stability PRIVATE DEMD_BENCH_WITH_API=1)
else()
  target_link_libraries(dem_bench_stability PRIVATE dem_core)
endif()
demd_warnings(dem_bench_stability)
