find_package(GTest REQUIRED)
include(GoogleTest)
file(GLOB CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/*_test.cc)
add_executable(core_tests ${CORE_TESTS})
target_link_libraries(core_tests PRIVATE dem_core GTest::gtest_main)
demd_warnings(core_tests)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

if(TARGET dem_api)
  file(GLOB API_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*_test.cc)
  add_executable(api_tests ${API_TESTS})
  target_link_libraries(api_tests PRIVATE dem_api GTest::gtest_main)
  target_compile_definitions(api_tests PRIVATE DEMD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  demd_warnings(api_tests)
  gtest_discover_tests(api_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt AND TARGET dem_server)
  add_subdirectory(server)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/web/CMakeLists.txt AND TARGET demd)
  include(web/CMakeLists.txt)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt AND TARGET demd)
  include(python/CMakeLists.txt)
endif()

if(TARGET dem)
  add_test(NAME dem_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli/dem_cli_test.sh $<TARGET_FILE:dem>)
  set_tests_properties(dem_cli PROPERTIES TIMEOUT 120)
endif()

# The Slurm executor against a real one-node Slurm cluster (tests/slurm/cluster.sh; the packages
# come from scripts/setup.sh). It fails, saying so, where Slurm is not installed.
if(TARGET demd AND TARGET dem)
  add_test(NAME slurm_executor
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_executor_test.py
                   $<TARGET_FILE:demd> $<TARGET_FILE:dem>)
  # its jobs need the cores: alone, the kill -9 and the cancel land while they run
  set_tests_properties(slurm_executor PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
endif()

# The benchmark's analysis scripts (bench/accuracy/*.py) on synthetic sweep rows: the figures the
# API embeds from docs/ come from them (pytest and numpy from scripts/setup.sh).
add_test(NAME bench_analysis
         COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/bench)
set_tests_properties(bench_analysis PROPERTIES TIMEOUT 120 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
