// openapi.cc: server/openapi.json completed with the catalog's job schema and the shared
// responses (see openapi.h).
#include "server/openapi.h"

#include "api/job_schema.h"
#include "server/openapi_json.h"

namespace server {

using nlohmann::json;

namespace {

json build() {
  json doc = json::parse(kOpenApiJson);
  json job = api::job_json_schema();
  job.erase("$schema");  // the document's dialect (OpenAPI 3.1: draft 2020-12) already
  doc["components"]["schemas"]["Job"] = std::move(job);
  auto ref = [](const char* name) { return json{{"$ref", std::string("#/components/responses/") + name}}; };
  for (auto& [path, item] : doc["paths"].items()) {
    for (auto& [method, op] : item.items()) {
      if (method == "parameters") continue;
      json& r = op["responses"];
      if (!r.contains("401")) r["401"] = ref("Unauthorized");
      if (!r.contains("421")) r["421"] = ref("Misdirected");
      if (!r.contains("500")) r["500"] = ref("Internal");
      if (method != "get" && !r.contains("403")) r["403"] = ref("Forbidden");
    }
  }
  return doc;
}

}  // namespace

const json& openapi_document() {
  static const json doc = build();
  return doc;
}

const std::string& openapi_text() {
  static const std::string text = openapi_document().dump();
  return text;
}

}  // namespace server
