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
      // the token check and the host and cross-site checks come before any route
      // (Api::handle), the header's limits before the request reaches it (http_front.cc)
      auto add = [&r, &ref](const char* code, const char* name) {
        if (!r.contains(code)) r[code] = ref(name);
      };
      add("401", "Unauthorized");
      add("408", "RequestTimeout");
      add("421", "Misdirected");
      add("431", "HeadersTooLarge");
      add("500", "Internal");
      if (method != "get") add("403", "Forbidden");
      if (method == "post") add("411", "LengthRequired");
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
