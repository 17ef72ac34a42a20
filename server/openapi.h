// openapi.h: the OpenAPI 3.1 description of /api/v1, served at GET /api/v1/openapi.json.
//
// server/openapi.json (embedded at configure time) describes every route of Api::routes(), its
// parameters, bodies, responses, problems and event-stream messages; openapi_document() adds
// what comes from code: the job schema of the scene catalog (api::job_json_schema()) as
// components/schemas/Job, and the responses every operation shares (401, 408, 421, 431, 500;
// 403 for a write, 411 for a POST). Tests (tests/server/openapi_test.cc) hold the document and the route table together
// and check the daemon's answers against it.
//
// Threads: openapi_document() may be called from any thread (built once, then read-only).
#pragma once
#include <string>

#include <nlohmann/json.hpp>

namespace server {

// The complete document.
const nlohmann::json& openapi_document();

// The same, as the JSON text served.
const std::string& openapi_text();

}  // namespace server
