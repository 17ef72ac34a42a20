# Browser test of the web console (web/): headless Chromium driven by playwright-core against a
# real demd on a free loopback port. Included by tests/CMakeLists.txt when present. Skipped
# (exit 77) when node, /usr/bin/chromium or tests/web/node_modules is missing.
if(TARGET demd)
  add_test(NAME web_console
           COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/run_test.sh $<TARGET_FILE:demd>
                   ${CMAKE_BINARY_DIR}/web-test)
  set_tests_properties(web_console PROPERTIES
                       SKIP_RETURN_CODE 77
                       TIMEOUT 300
                       ENVIRONMENT "DEMD_WEB_DIR=${PROJECT_SOURCE_DIR}/web")
endif()
