# server/: the job daemon (demd) and the command-line client (dem).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

set(DEMD_WEB_DIR "${PROJECT_SOURCE_DIR}/web" CACHE PATH "Default folder of the web UI served by demd")
# Development only: build against a stand-in for api/job_schema.h and api/job_runner.h
# (tests/server/api_stub.cc) while the real ones are not implemented yet.
option(DEMD_SERVER_API_STUB "Link the server against the api stand-in (development only)" OFF)

file(GLOB SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER SERVER_SOURCES EXCLUDE REGEX ".*_main\\.cc$")
add_library(dem_server STATIC ${SERVER_SOURCES})
target_include_directories(dem_server PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(dem_server PUBLIC DEMD_WEB_DIR="${DEMD_WEB_DIR}")
if(DEMD_SERVER_API_STUB)
  add_library(dem_api_stub STATIC ${PROJECT_SOURCE_DIR}/tests/server/api_stub.cc)
  target_include_directories(dem_api_stub PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(dem_api_stub PUBLIC nlohmann_json::nlohmann_json Threads::Threads)
  target_link_libraries(dem_server PUBLIC dem_api_stub)
else()
  target_link_libraries(dem_server PUBLIC dem_api)
endif()
target_link_libraries(dem_server PUBLIC PkgConfig::HTTPLIB SQLite::SQLite3 nlohmann_json::nlohmann_json
                      Threads::Threads)
demd_warnings(dem_server)

# GET /api/v1/openapi.json serves server/openapi.json (completed in openapi.cc), embedded at
# configure time; editing it reconfigures.
set(DEMD_OPENAPI ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DEMD_OPENAPI})
file(READ ${DEMD_OPENAPI} DEMD_OPENAPI_JSON)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/openapi_json.h.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/server/openapi_json.h @ONLY)
target_include_directories(dem_server PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

add_executable(demd ${CMAKE_CURRENT_SOURCE_DIR}/demd_main.cc)
target_link_libraries(demd PRIVATE dem_server)
demd_warnings(demd)

add_executable(dem ${CMAKE_CURRENT_SOURCE_DIR}/dem_main.cc)
target_link_libraries(dem PRIVATE dem_server)
demd_warnings(dem)

# Development builds with the stand-in build the server tests from here as well (the top-level
# tests/CMakeLists.txt adds tests/server in normal builds; the second inclusion is a no-op).
if(DEMD_SERVER_API_STUB)
  find_package(GTest REQUIRED)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/server ${CMAKE_CURRENT_BINARY_DIR}/tests_dev)
endif()
