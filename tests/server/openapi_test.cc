// The OpenAPI document (GET /api/v1/openapi.json, server/openapi.json + server/openapi.cc)
// against the route table and against a running daemon.
//
// OpenApi.DocumentAndRouteTableListTheSameOperations fails when a row is added to
// Api::routes() (a new /api/v1 route) without its operation in server/openapi.json, or the
// other way round; OpenApi.ContractWalk fails when an operation of the document has no request
// below that exercises it. So whoever adds a route describes it in the document and adds one
// scenario to ContractWalk: the document cannot drift from what the daemon serves.
//
// The walk runs a real daemon in-process (tests/server/test_daemon.h) with the real runner on
// tiny jobs, asks every operation for its success and for its documented errors, and
// checks each answer's status against the operation's responses, its Content-Type against the
// response's content, and each JSON body (and each event-stream message) against the schema
// there, with the small JSON Schema checker below (the keywords the document uses; a keyword it
// does not know fails the test rather than passing unchecked).
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "server/client.h"
#include "server/http_api.h"
#include "server/openapi.h"
#include "tests/server/test_daemon.h"

namespace {

using nlohmann::json;
using testing_server::TestDaemon;

// ---- a JSON Schema (draft 2020-12) checker of the keywords the document uses ----------------

const std::set<std::string>& annotation_keywords() {
  static const std::set<std::string> k = {"description", "title", "default", "x-unit",
                                          "contentMediaType", "$schema", "examples"};
  return k;
}

class SchemaChecker {
 public:
  explicit SchemaChecker(const json& doc) : doc_(doc) {}

  // Every problem of `v` against `schema`, each as "PATH: what"; empty when it conforms.
  std::vector<std::string> check(const json& v, const json& schema, const std::string& at = "") const {
    std::vector<std::string> out;
    run(v, schema, at.empty() ? "(body)" : at, out, 0);
    return out;
  }

  // Keywords of `schema` (and its subschemas) that the checker does not know.
  void lint(const json& schema, const std::string& at, std::vector<std::string>& out) const {
    if (schema.is_boolean()) return;
    if (!schema.is_object()) {
      out.push_back(at + ": a schema must be an object");
      return;
    }
    for (auto& [k, sub] : schema.items()) {
      if (annotation_keywords().count(k) || kChecks.count(k)) {
        if (k == "properties") {
          for (auto& [name, s] : sub.items()) lint(s, at + "/properties/" + name, out);
        } else if (k == "items" || k == "additionalProperties" || k == "not") {
          lint(sub, at + "/" + k, out);
        } else if (k == "oneOf" || k == "anyOf" || k == "allOf") {
          for (std::size_t i = 0; i < sub.size(); ++i) lint(sub[i], at + "/" + k + "/" + std::to_string(i), out);
        } else if (k == "$ref" && !resolve(sub.get<std::string>())) {
          out.push_back(at + ": $ref " + sub.get<std::string>() + " does not resolve");
        }
        continue;
      }
      out.push_back(at + ": keyword \"" + k + "\" is not known to this checker");
    }
  }

  const json* resolve(const std::string& ref) const {
    if (ref.rfind("#/", 0) != 0) return nullptr;
    const json::json_pointer p(ref.substr(1));
    return doc_.contains(p) ? &doc_.at(p) : nullptr;
  }

 private:
  inline static const std::set<std::string> kChecks = {
      "$ref", "type", "enum", "const", "properties", "required", "additionalProperties", "items",
      "minItems", "maxItems", "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum",
      "maxLength", "pattern", "oneOf", "anyOf", "allOf", "not"};

  static bool is_type(const json& v, const std::string& t) {
    if (t == "null") return v.is_null();
    if (t == "boolean") return v.is_boolean();
    if (t == "object") return v.is_object();
    if (t == "array") return v.is_array();
    if (t == "string") return v.is_string();
    if (t == "number") return v.is_number();
    if (t == "integer") {
      return v.is_number_integer() || (v.is_number_float() && std::floor(v.get<double>()) == v.get<double>());
    }
    return false;
  }

  void run(const json& v, const json& s, const std::string& at, std::vector<std::string>& out,
           int depth) const {
    if (depth > 64) {
      out.push_back(at + ": schema nests too deep (a $ref cycle?)");
      return;
    }
    if (s.is_boolean()) {
      if (!s.get<bool>()) out.push_back(at + ": no value is allowed here");
      return;
    }
    for (auto& [k, x] : s.items()) {
      if (annotation_keywords().count(k)) continue;
      if (!kChecks.count(k)) {
        out.push_back(at + ": keyword \"" + k + "\" is not known to this checker");
        continue;
      }
      if (k == "$ref") {
        const json* t = resolve(x.get<std::string>());
        if (!t) out.push_back(at + ": $ref " + x.get<std::string>() + " does not resolve");
        else run(v, *t, at, out, depth + 1);
      } else if (k == "type") {
        bool any = false;
        for (const json& t : x.is_array() ? x : json::array({x})) any |= is_type(v, t.get<std::string>());
        if (!any) out.push_back(at + ": " + v.dump().substr(0, 80) + " is not of type " + x.dump());
      } else if (k == "enum") {
        if (std::find(x.begin(), x.end(), v) == x.end()) out.push_back(at + ": " + v.dump() + " is not one of " + x.dump());
      } else if (k == "const") {
        if (v != x) out.push_back(at + ": " + v.dump() + " is not " + x.dump());
      } else if (k == "required") {
        if (v.is_object()) {
          for (const json& r : x) {
            if (!v.contains(r.get<std::string>())) out.push_back(at + ": lacks " + r.get<std::string>());
          }
        }
      } else if (k == "properties") {
        if (v.is_object()) {
          for (auto& [name, sub] : x.items()) {
            if (v.contains(name)) run(v[name], sub, at + "/" + name, out, depth + 1);
          }
        }
      } else if (k == "additionalProperties") {
        if (v.is_object()) {
          const json props = s.value("properties", json::object());
          for (auto& [name, val] : v.items()) {
            if (props.contains(name)) continue;
            if (x.is_boolean() && !x.get<bool>()) out.push_back(at + ": member " + name + " is not allowed");
            else run(val, x, at + "/" + name, out, depth + 1);
          }
        }
      } else if (k == "items") {
        if (v.is_array()) {
          for (std::size_t i = 0; i < v.size(); ++i) run(v[i], x, at + "/" + std::to_string(i), out, depth + 1);
        }
      } else if (k == "minItems" || k == "maxItems") {
        if (v.is_array() && (k == "minItems" ? v.size() < x.get<std::size_t>() : v.size() > x.get<std::size_t>())) {
          out.push_back(at + ": " + std::to_string(v.size()) + " items, " + k + " " + x.dump());
        }
      } else if (k == "minimum" || k == "maximum" || k == "exclusiveMinimum" || k == "exclusiveMaximum") {
        if (v.is_number()) {
          const double d = v.get<double>(), b = x.get<double>();
          const bool bad = k == "minimum" ? d < b : k == "maximum" ? d > b : k == "exclusiveMinimum" ? d <= b : d >= b;
          if (bad) out.push_back(at + ": " + v.dump() + " breaks " + k + " " + x.dump());
        }
      } else if (k == "maxLength") {
        if (v.is_string() && v.get<std::string>().size() > x.get<std::size_t>()) out.push_back(at + ": longer than " + x.dump());
      } else if (k == "pattern") {
        if (v.is_string() && !std::regex_search(v.get<std::string>(), std::regex(x.get<std::string>()))) {
          out.push_back(at + ": " + v.dump() + " does not match " + x.dump());
        }
      } else if (k == "oneOf" || k == "anyOf") {
        int matched = 0;
        std::vector<std::string> closest;  // the problems of the branch that came closest
        for (const json& sub : x) {
          std::vector<std::string> e;
          run(v, sub, at, e, depth + 1);
          if (e.empty()) ++matched;
          else if (closest.empty() || e.size() < closest.size()) closest = e;
        }
        if (k == "oneOf" ? matched != 1 : matched == 0) {
          out.push_back(at + ": matches " + std::to_string(matched) + " of the " + k +
                        (closest.empty() ? "" : " (closest: " + closest.front() + ")"));
        }
      } else if (k == "allOf") {
        for (const json& sub : x) run(v, sub, at, out, depth + 1);
      } else if (k == "not") {
        std::vector<std::string> e;
        run(v, x, at, e, depth + 1);
        if (e.empty()) out.push_back(at + ": matches a schema it must not (not " + x.dump().substr(0, 60) + ")");
      }
    }
  }

  const json& doc_;
};

const std::set<std::string> kMethods = {"get", "put", "post", "delete", "patch", "head", "options", "trace"};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// "get /api/v1/jobs/{id}" for every operation of the document.
std::set<std::string> document_operations(const json& doc) {
  std::set<std::string> out;
  for (auto& [path, item] : doc.at("paths").items()) {
    for (auto& [method, op] : item.items()) {
      if (kMethods.count(method)) out.insert(method + " " + path);
    }
  }
  return out;
}

std::set<std::string> table_operations() {
  std::set<std::string> out;
  for (const auto& r : server::Api::routes()) out.insert(lower(r.method) + " " + r.pattern);
  return out;
}

}  // namespace

TEST(OpenApi, CheckerFindsEachKindOfMismatch) {
  // the checker the walk relies on: one wrong body for each keyword it checks
  const json doc = {{"components", {{"schemas", {{"Id", {{"type", "string"}, {"pattern", "^[0-9a-f]{4}$"}}}}}}}};
  SchemaChecker c(doc);
  const json s = {{"type", "object"}, {"required", {"id", "n"}}, {"additionalProperties", false},
                  {"properties", {{"id", {{"$ref", "#/components/schemas/Id"}}},
                                  {"n", {{"type", "integer"}, {"minimum", 1}, {"exclusiveMaximum", 10}}},
                                  {"x", {{"type", {"number", "null"}}}},
                                  {"k", {{"enum", {"a", "b"}}}},
                                  {"c", {{"const", 1}}},
                                  {"v", {{"type", "array"}, {"maxItems", 2}, {"items", {{"type", "number"}}}}},
                                  {"o", {{"oneOf", {{{"type", "string"}}, {{"maxLength", 3}}}}}},
                                  {"t", {{"not", {{"type", "boolean"}}}}}}}};
  EXPECT_TRUE(c.check(json{{"id", "00af"}, {"n", 3.0}, {"x", nullptr}, {"k", "b"}, {"c", 1}, {"v", {1, 2}}, {"o", 5}}, s).empty());
  for (const json& bad : {json{{"n", 3}},                                  // required
                          json{{"id", "00af"}, {"n", 3}, {"zz", 1}},        // additionalProperties
                          json{{"id", "xyz"}, {"n", 3}},                    // $ref'd pattern
                          json{{"id", "00af"}, {"n", 2.5}},                 // integer
                          json{{"id", "00af"}, {"n", 0}},                   // minimum
                          json{{"id", "00af"}, {"n", 10}},                  // exclusiveMaximum
                          json{{"id", "00af"}, {"n", 3}, {"x", "s"}},       // type list
                          json{{"id", "00af"}, {"n", 3}, {"k", "c"}},       // enum
                          json{{"id", "00af"}, {"n", 3}, {"c", 2}},         // const
                          json{{"id", "00af"}, {"n", 3}, {"v", {1, 2, 3}}}, // maxItems
                          json{{"id", "00af"}, {"n", 3}, {"v", {"a"}}},     // items
                          json{{"id", "00af"}, {"n", 3}, {"o", "ab"}},      // oneOf: both match
                          json{{"id", "00af"}, {"n", 3}, {"t", true}}}) {   // not
    EXPECT_FALSE(c.check(bad, s).empty()) << bad.dump();
  }
  std::vector<std::string> lint;
  c.lint(json{{"type", "object"}, {"propertyNames", {{"maxLength", 2}}}}, "#", lint);
  EXPECT_EQ(lint.size(), 1u) << "a keyword the checker does not know must be reported";
}

TEST(OpenApi, DocumentAndRouteTableListTheSameOperations) {
  // A route added to Api::routes() must be described in server/openapi.json (and a described
  // operation must exist): this is what keeps new routes (studies, ...) in the document.
  const json& doc = server::openapi_document();
  const auto documented = document_operations(doc);
  const auto table = table_operations();
  for (const auto& op : table) {
    EXPECT_TRUE(documented.count(op)) << op << " is in Api::routes() but not in server/openapi.json's paths";
  }
  for (const auto& op : documented) {
    EXPECT_TRUE(table.count(op)) << "server/openapi.json describes " << op << ", which Api::routes() lacks";
  }
  EXPECT_EQ(documented.size(), server::Api::routes().size());
}

TEST(OpenApi, DocumentIsWellFormed) {
  const json& doc = server::openapi_document();
  SchemaChecker checker(doc);
  EXPECT_EQ(doc.value("openapi", "").rfind("3.1.", 0), 0u);
  ASSERT_TRUE(doc.contains("info") && doc["info"].contains("title") && doc["info"].contains("version"));
  std::vector<std::string> problems;
  std::set<std::string> operation_ids;
  for (auto& [name, s] : doc["components"]["schemas"].items()) checker.lint(s, "#/components/schemas/" + name, problems);
  for (auto entry = doc["paths"].begin(); entry != doc["paths"].end(); ++entry) {
    const std::string path = entry.key();
    const json& item = entry.value();
    // each {parameter} of the path is declared as a path parameter, and nothing else is
    std::set<std::string> in_path, at_path;
    static const std::regex kParam("\\{([^}]+)\\}");
    for (std::sregex_iterator it(path.begin(), path.end(), kParam), end; it != end; ++it) {
      in_path.insert((*it)[1]);
    }
    auto params_of = [&](const json& list, std::set<std::string>& declared) {
      for (const json& p0 : list) {
        const json* p = p0.contains("$ref") ? checker.resolve(p0["$ref"].get<std::string>()) : &p0;
        if (!p) {
          problems.push_back(path + ": parameter " + p0.dump() + " does not resolve");
          continue;
        }
        if (p->value("in", "") == "path") {
          declared.insert(p->value("name", ""));
          if (!p->value("required", false)) problems.push_back(path + ": path parameter " + p->value("name", "") + " must be required");
        }
        if (p->contains("schema")) checker.lint((*p)["schema"], path + " parameter " + p->value("name", ""), problems);
      }
    };
    params_of(item.value("parameters", json::array()), at_path);
    for (auto& [method, op] : item.items()) {
      if (!kMethods.count(method)) continue;
      const std::string where = method + " " + path;
      std::set<std::string> declared = at_path;
      params_of(op.value("parameters", json::array()), declared);
      if (declared != in_path) problems.push_back(where + ": the path parameters declared are not the path's");
      if (!op.contains("operationId") || !operation_ids.insert(op["operationId"].get<std::string>()).second) {
        problems.push_back(where + ": operationId missing or not unique");
      }
      if (!op.contains("responses") || op["responses"].empty()) problems.push_back(where + ": no responses");
      for (auto& [code, r0] : op["responses"].items()) {
        const json* r = r0.contains("$ref") ? checker.resolve(r0["$ref"].get<std::string>()) : &r0;
        if (!r) {
          problems.push_back(where + " " + code + ": response does not resolve");
          continue;
        }
        if (!r->contains("description")) problems.push_back(where + " " + code + ": response without a description");
        const json content = r->value("content", json::object());
        for (auto& [type, media] : content.items()) {
          if (media.contains("schema")) checker.lint(media["schema"], where + " " + code + " " + type, problems);
        }
      }
      if (op.contains("requestBody")) {
        for (auto& [type, media] : op["requestBody"]["content"].items()) checker.lint(media["schema"], where + " body " + type, problems);
      }
    }
  }
  EXPECT_TRUE(problems.empty()) << [&] {
    std::string s;
    for (auto& p : problems) s += p + "\n";
    return s;
  }();
}

TEST(OpenApi, JobSchemaIsTheCatalogsAndJudgesJobsAsValidateJobDoes) {
  const json& doc = server::openapi_document();
  const json& job = doc["components"]["schemas"]["Job"];
  ASSERT_TRUE(job.contains("oneOf"));
  EXPECT_EQ(job, [] {
    json j = api::job_json_schema();
    j.erase("$schema");
    return j;
  }());
  SchemaChecker checker(doc);
  // valid jobs pass; a job with a field out of range, of the wrong type, an unknown member or
  // an unknown scene fails at that field, as validate_job says
  for (const json& good : {json{{"scene", "box_settle"}}, api::default_job("earth_pressure"),
                           json{{"scene", "earth_pressure"}, {"numerics", {{"preset", "fast"}}}}}) {
    EXPECT_TRUE(checker.check(good, job).empty()) << good.dump();
    EXPECT_TRUE(api::validate_job(good).empty());
  }
  for (const json& bad : {json{{"scene", "box_settle"}, {"params", {{"count", 0}}}},
                          json{{"scene", "earth_pressure"}, {"params", {{"d50", "big"}}}},
                          json{{"scene", "earth_pressure"}, {"params", {{"bogus", 1}}}},
                          json{{"scene", "box_settle"}, {"output", {{"frames_at", {0.1, -1}}}}},
                          json{{"scene", "nope"}}, json{{"params", json::object()}}}) {
    EXPECT_FALSE(checker.check(bad, job).empty()) << bad.dump();
    EXPECT_FALSE(api::validate_job(bad).empty()) << bad.dump();
  }
}

namespace {

// The contract walk's state: the document, and which operations and statuses were exercised.
struct Walk {
  const json& doc = server::openapi_document();
  SchemaChecker checker{doc};
  std::map<std::string, std::set<int>> seen;  // operation -> statuses answered

  // The operation `op` ("get /api/v1/jobs/{id}") answered `status` with `type` and `body`:
  // checks them against the document.
  void answer(const std::string& op, int status, const std::string& content_type,
              const std::string& body, const std::string& what) {
    SCOPED_TRACE(what + " (" + op + " -> " + std::to_string(status) + ")");
    const auto sp = op.find(' ');
    const json::json_pointer at("/paths/" + [&] {
      std::string p = op.substr(sp + 1), e;
      for (char c : p) e += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
      return e;
    }() + "/" + op.substr(0, sp));
    ASSERT_TRUE(doc.contains(at)) << "the document has no operation " << op;
    const json& responses = doc.at(at).at("responses");
    const std::string code = std::to_string(status);
    ASSERT_TRUE(responses.contains(code)) << op << " answered " << status << ", which its responses do not list: " << body.substr(0, 300);
    seen[op].insert(status);
    const json* r = &responses[code];
    if (r->contains("$ref")) r = checker.resolve((*r)["$ref"].get<std::string>());
    ASSERT_TRUE(r);
    const json content = r->value("content", json::object());
    if (content.empty()) {
      EXPECT_TRUE(body.empty()) << "a response without content has a body";
      return;
    }
    std::string media = lower(content_type.substr(0, content_type.find(';')));
    ASSERT_TRUE(content.contains(media)) << "Content-Type " << content_type << " is not among " << content.dump().substr(0, 200);
    const json& m = content[media];
    if (media == "application/json" || media == "application/problem+json") {
      const json v = json::parse(body, nullptr, false);
      ASSERT_FALSE(v.is_discarded()) << "not JSON: " << body.substr(0, 200);
      for (const auto& e : checker.check(v, m.at("schema"))) ADD_FAILURE() << e;
    } else if (media == "text/event-stream") {
      // each message (as an SSE parser sees it) against the Event schema
      const json& ev = m.at("x-demd-event");
      int n = 0;
      for (const json& msg : sse_messages(body)) {
        ++n;
        for (const auto& e : checker.check(msg, ev, "event " + msg.value("id", "(no id)"))) ADD_FAILURE() << e;
      }
      EXPECT_GT(n, 0) << "the stream carried no event";
    }
  }

  // {"id", "event", "data": parsed} of each message of an event stream's text, as the CLI's
  // parser (server/client.h) reads them
  static std::vector<json> sse_messages(const std::string& text) {
    std::vector<json> out;
    server::SseParser parser([&out](const server::SseParser::Message& m) {
      json msg = {{"event", m.event}, {"data", json::parse(m.data, nullptr, false)}};
      if (!m.id.empty()) msg["id"] = m.id;
      out.push_back(std::move(msg));
    });
    parser.feed(text.data(), text.size());
    return out;
  }
};

}  // namespace

TEST(OpenApi, ContractWalk) {
  TestDaemon t(nullptr);  // the real runner
  Walk w;
  auto& cli = *t.cli;
  auto check = [&](const std::string& op, const httplib::Result& res, int expect, const std::string& what) {
    ASSERT_TRUE(res) << what << ": no answer";
    EXPECT_EQ(res->status, expect) << what << ": " << res->body.substr(0, 300);
    w.answer(op, res->status, res->get_header_value("Content-Type"), res->body, what);
  };
  // 150 grains pushed to u/h = 0.05 (about a second on one thread): three frames with grids
  const json small = {{"scene", "earth_pressure"},
                      {"params", {{"d50", 0.01}, {"count", 150}, {"length", 0.15}, {"height", 0.1},
                                  {"wall_velocity", 0.2}, {"u_over_h_end", 0.05}, {"settle_max_time", 1.0}}},
                      {"output", {{"frames_at", {0.02}}, {"frame_every", 0.02}}}};
  const json slow = {{"scene", "box_settle"}, {"params", {{"count", 60}, {"box", {0.02, 0.04, 0.02}}, {"duration", 100}}}};

  // jobs
  httplib::Headers key = {{"Idempotency-Key", "contract-1"}};
  auto sub = cli.Post("/api/v1/jobs", key, small.dump(), "application/json");
  check("post /api/v1/jobs", sub, 201, "submit");
  const std::string id = json::parse(sub->body).value("id", "");
  check("post /api/v1/jobs", cli.Post("/api/v1/jobs", key, small.dump(), "application/json"), 200, "same key, same body");
  check("post /api/v1/jobs", cli.Post("/api/v1/jobs", key, slow.dump(), "application/json"), 409, "same key, other body");
  check("post /api/v1/jobs", cli.Post("/api/v1/jobs", R"({"scene":"box_settle","params":{"count":-1,"x":1}})", "application/json"), 422, "invalid job");
  check("post /api/v1/jobs", cli.Post("/api/v1/jobs", "{", "application/json"), 400, "malformed JSON");
  check("post /api/v1/jobs", cli.Post("/api/v1/jobs", small.dump(), "text/plain"), 415, "not JSON");
  check("get /api/v1/jobs/{id}", cli.Get("/api/v1/jobs/" + id), 200, "a job");
  check("get /api/v1/jobs/{id}", cli.Get("/api/v1/jobs/0123456789abcdef"), 404, "no such job");
  check("get /api/v1/jobs", cli.Get("/api/v1/jobs?limit=1"), 200, "list");
  check("get /api/v1/jobs", cli.Get("/api/v1/jobs?state=bogus"), 400, "bad state filter");
  check("get /api/v1/jobs", cli.Get("/api/v1/jobs?limit=0"), 400, "bad limit");
  ASSERT_EQ(t.wait_state(id, "succeeded", std::chrono::seconds(120)).value("state", ""), "succeeded");
  check("get /api/v1/jobs/{id}", cli.Get("/api/v1/jobs/" + id), 200, "a job that succeeded");

  // results
  check("get /api/v1/jobs/{id}/series", cli.Get("/api/v1/jobs/" + id + "/series"), 200, "series");
  auto frames = cli.Get("/api/v1/jobs/" + id + "/frames");
  check("get /api/v1/jobs/{id}/frames", frames, 200, "frames");
  ASSERT_GE(json::parse(frames->body).size(), 2u);
  for (const char* f : {"rotation", "void_ratio", "particles", "contacts", "vortices"}) {
    check("get /api/v1/jobs/{id}/fields/{name}", cli.Get("/api/v1/jobs/" + id + "/fields/" + f), 200, f);
  }
  check("get /api/v1/jobs/{id}/fields/{name}", cli.Get("/api/v1/jobs/" + id + "/fields/rotation?frame=0"), 200, "frame 0");
  check("get /api/v1/jobs/{id}/fields/{name}", cli.Get("/api/v1/jobs/" + id + "/fields/rotation?frame=x"), 400, "bad frame");
  check("get /api/v1/jobs/{id}/fields/{name}", cli.Get("/api/v1/jobs/" + id + "/fields/rotation?frame=999"), 404, "no such frame");
  check("get /api/v1/jobs/{id}/fields/{name}", cli.Get("/api/v1/jobs/" + id + "/fields/nope"), 404, "no such field");
  check("get /api/v1/jobs/{id}/result", cli.Get("/api/v1/jobs/" + id + "/result"), 200, "result.h5");
  check("get /api/v1/jobs/{id}/result", cli.Get("/api/v1/jobs/" + id + "/result?format=xdmf"), 200, "result.xdmf");
  check("get /api/v1/jobs/{id}/result", cli.Get("/api/v1/jobs/" + id + "/result?format=zip"), 400, "bad format");

  // events: the ended job's stream replays its events and ends; the global one replays from 0
  check("get /api/v1/jobs/{id}/events", cli.Get("/api/v1/jobs/" + id + "/events"), 200, "a job's stream");
  check("get /api/v1/jobs/{id}/events", cli.Get("/api/v1/jobs/" + id + "/events", {{"Last-Event-ID", "x"}}), 400, "bad Last-Event-ID");
  {
    std::string text;
    auto res = cli.Get("/api/v1/events?last_event_id=0", [&](const char* d, size_t n) {
      text.append(d, n);
      return Walk::sse_messages(text).size() < 3;  // enough to check; the stream goes on
    });
    // the receiver's stop ends the request with an error after the headers came: check the text
    ASSERT_GE(Walk::sse_messages(text).size(), 3u);
    w.answer("get /api/v1/events", 200, "text/event-stream", text, "the global stream");
  }
  check("get /api/v1/events", cli.Get("/api/v1/events?last_event_id=-3"), 400, "bad last_event_id");

  // cancel, retry, delete files
  const std::string slow_id = t.submit(slow);
  t.wait_state(slow_id, "running");
  auto cancel = cli.Delete("/api/v1/jobs/" + slow_id);
  ASSERT_TRUE(cancel);
  EXPECT_TRUE(cancel->status == 200 || cancel->status == 202) << cancel->body;
  w.answer("delete /api/v1/jobs/{id}", cancel->status, cancel->get_header_value("Content-Type"), cancel->body, "cancel");
  t.wait_state(slow_id, "cancelled");
  check("delete /api/v1/jobs/{id}", cli.Delete("/api/v1/jobs/" + slow_id), 409, "cancel an ended job");
  check("get /api/v1/jobs/{id}/result", cli.Get("/api/v1/jobs/" + slow_id + "/result"), 404, "no result");
  check("post /api/v1/jobs/{id}/retry", cli.Post("/api/v1/jobs/" + slow_id + "/retry"), 200, "retry");
  check("post /api/v1/jobs/{id}/retry", cli.Post("/api/v1/jobs/" + slow_id + "/retry"), 409, "retry a live job");
  check("delete /api/v1/jobs/{id}/files", cli.Delete("/api/v1/jobs/" + slow_id + "/files"), 409, "files of a live job");
  cli.Delete("/api/v1/jobs/" + slow_id);
  t.wait_state(slow_id, "cancelled");
  check("delete /api/v1/jobs/{id}/files", cli.Delete("/api/v1/jobs/" + slow_id + "/files"), 200, "delete files");
  check("get /api/v1/jobs/{id}/series", cli.Get("/api/v1/jobs/" + slow_id + "/series"), 410, "deleted series");
  check("get /api/v1/jobs/{id}/frames", cli.Get("/api/v1/jobs/" + slow_id + "/frames"), 410, "deleted frames");

  // packings
  const std::string csv = "x,y,z,r\n0.01,0.01,0,0.002\n0.02,0.01,0,0.002\n";
  auto up = cli.Post("/api/v1/packings", csv, "text/csv");
  check("post /api/v1/packings", up, 201, "upload");
  check("post /api/v1/packings", cli.Post("/api/v1/packings", csv, "text/csv"), 200, "the same bytes");
  check("post /api/v1/packings", cli.Post("/api/v1/packings", "x,y\n1,2\n", "text/csv"), 422, "not a packing");
  check("post /api/v1/packings", cli.Post("/api/v1/packings", csv, "application/json"), 415, "not CSV");
  const std::string pid = json::parse(up->body).value("id", "");
  check("get /api/v1/packings", cli.Get("/api/v1/packings"), 200, "list packings");
  check("get /api/v1/packings/{id}", cli.Get("/api/v1/packings/" + pid), 200, "a packing");
  check("get /api/v1/packings/{id}/csv", cli.Get("/api/v1/packings/" + pid + "/csv"), 200, "its CSV");
  check("delete /api/v1/packings/{id}", cli.Delete("/api/v1/packings/" + pid), 204, "delete it");
  check("get /api/v1/packings/{id}", cli.Get("/api/v1/packings/" + pid), 404, "deleted packing");
  check("get /api/v1/packings/{id}/csv", cli.Get("/api/v1/packings/" + pid + "/csv"), 404, "deleted CSV");
  check("delete /api/v1/packings/{id}", cli.Delete("/api/v1/packings/" + pid), 404, "delete again");

  // studies: two replicas of the small job, then a study of the slow one to cancel and retry
  auto poll_study = [&](const std::string& sid, const std::string& state) {
    for (int i = 0; i < 1200; ++i) {
      auto r = cli.Get("/api/v1/studies/" + sid + "?table=false");
      if (r && r->status == 200 && json::parse(r->body).value("state", "") == state) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
  };
  const json study = {{"name", "contract"}, {"base", small}, {"replicas", 2}};
  auto ss = cli.Post("/api/v1/studies", study.dump(), "application/json");
  check("post /api/v1/studies", ss, 201, "a study");
  const std::string sid = json::parse(ss->body).value("id", "");
  const json bad_study = {{"base", small}, {"grid", {{"/params/d50", {0.01, -1.0}}}}};
  check("post /api/v1/studies", cli.Post("/api/v1/studies", bad_study.dump(), "application/json"), 422, "a bad member");
  check("post /api/v1/studies", cli.Post("/api/v1/studies", json{{"base", small}, {"grid", {{"d50", {1}}}}}.dump(), "application/json"), 422, "a bad pointer");
  check("post /api/v1/studies", cli.Post("/api/v1/studies", json{{"base", small}, {"replicas", 5000}}.dump(), "application/json"), 422, "too many members");
  check("post /api/v1/studies", cli.Post("/api/v1/studies", "{", "application/json"), 400, "malformed study");
  check("post /api/v1/studies", cli.Post("/api/v1/studies", study.dump(), "text/plain"), 415, "a study not as JSON");
  check("get /api/v1/studies", cli.Get("/api/v1/studies"), 200, "list studies");
  check("get /api/v1/studies", cli.Get("/api/v1/studies?limit=0"), 400, "bad limit");
  check("get /api/v1/studies/{id}", cli.Get("/api/v1/studies/0123456789abcdef"), 404, "no such study");
  check("get /api/v1/studies/{id}", cli.Get("/api/v1/studies/" + sid + "?points=1"), 400, "bad points");
  ASSERT_TRUE(poll_study(sid, "succeeded"));
  check("get /api/v1/studies/{id}", cli.Get("/api/v1/studies/" + sid), 200, "a study that succeeded");
  check("get /api/v1/studies/{id}", cli.Get("/api/v1/studies/" + sid + "?table=false"), 200, "without its table");
  check("get /api/v1/studies/{id}/table.csv", cli.Get("/api/v1/studies/" + sid + "/table.csv"), 200, "table.csv");
  check("get /api/v1/studies/{id}/table.csv", cli.Get("/api/v1/studies/0123456789abcdef/table.csv"), 404, "no such study's CSV");
  check("get /api/v1/studies/{id}/table.h5", cli.Get("/api/v1/studies/" + sid + "/table.h5"), 200, "table.h5");
  check("get /api/v1/studies/{id}/table.h5", cli.Get("/api/v1/studies/0123456789abcdef/table.h5"), 404, "no such study's HDF5");
  check("delete /api/v1/studies/{id}", cli.Delete("/api/v1/studies/" + sid), 409, "cancel an ended study");
  check("post /api/v1/studies/{id}/retry", cli.Post("/api/v1/studies/" + sid + "/retry"), 409, "nothing to retry");
  check("post /api/v1/studies/{id}/retry", cli.Post("/api/v1/studies/0123456789abcdef/retry"), 404, "retry no such study");
  check("delete /api/v1/studies/{id}", cli.Delete("/api/v1/studies/0123456789abcdef"), 404, "cancel no such study");
  auto ss2 = cli.Post("/api/v1/studies", json{{"base", slow}, {"replicas", 2}}.dump(), "application/json");
  check("post /api/v1/studies", ss2, 201, "a slow study");
  const std::string sid2 = json::parse(ss2->body).value("id", "");
  ASSERT_TRUE(poll_study(sid2, "running"));
  auto sc = cli.Delete("/api/v1/studies/" + sid2);
  ASSERT_TRUE(sc);
  EXPECT_TRUE(sc->status == 200 || sc->status == 202) << sc->body;
  w.answer("delete /api/v1/studies/{id}", sc->status, sc->get_header_value("Content-Type"), sc->body, "cancel a study");
  ASSERT_TRUE(poll_study(sid2, "cancelled"));
  check("post /api/v1/studies/{id}/retry", cli.Post("/api/v1/studies/" + sid2 + "/retry"), 200, "retry a study");
  auto sc2 = cli.Delete("/api/v1/studies/" + sid2);
  ASSERT_TRUE(sc2);
  w.answer("delete /api/v1/studies/{id}", sc2->status, sc2->get_header_value("Content-Type"), sc2->body, "cancel it again");
  ASSERT_TRUE(poll_study(sid2, "cancelled"));

  // meta
  check("get /api/v1/scenes", cli.Get("/api/v1/scenes"), 200, "scenes");
  check("get /api/v1/health", cli.Get("/api/v1/health"), 200, "health");
  check("get /api/v1/metrics", cli.Get("/api/v1/metrics"), 200, "metrics");
  auto self = cli.Get("/api/v1/openapi.json");
  check("get /api/v1/openapi.json", self, 200, "the document");
  EXPECT_EQ(json::parse(self->body), w.doc);

  // every operation of the document was asked, and answered with a success
  for (const auto& op : document_operations(w.doc)) {
    const auto it = w.seen.find(op);
    const bool ok = it != w.seen.end() &&
                    std::any_of(it->second.begin(), it->second.end(), [](int s) { return s < 300; });
    EXPECT_TRUE(ok) << op << " has no successful request in OpenApi.ContractWalk: add one";
  }
}

namespace {

// The answer to one request sent as raw bytes (requests an HTTP client library would not send).
struct RawAnswer {
  int status = 0;
  std::string content_type, body;
};

RawAnswer raw_request(int port, const std::string& bytes) {
  RawAnswer out;
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return out;
  timeval tv{10, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  std::string in;
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(bytes.size())) {
    char buf[4096];
    for (ssize_t n; (n = recv(fd, buf, sizeof buf, 0)) > 0;) in.append(buf, static_cast<std::size_t>(n));
  }
  close(fd);
  const auto head_end = in.find("\r\n\r\n");
  if (in.rfind("HTTP/1.1 ", 0) != 0 || head_end == std::string::npos) return out;
  out.status = std::atoi(in.c_str() + 9);
  out.body = in.substr(head_end + 4);
  const std::string head = lower(in.substr(0, head_end));
  const auto ct = head.find("\r\ncontent-type: ");
  if (ct != std::string::npos) {
    const auto from = ct + 16;
    out.content_type = head.substr(from, head.find("\r\n", from) - from);
  }
  return out;
}

}  // namespace

TEST(OpenApi, RefusalsBeforeTheRoutesAreDescribed) {
  // what the token, host and cross-site checks (Api::handle) and the HTTP front (its header
  // limits) answer, on any route, is what the document says every operation may answer
  TestDaemon t(nullptr, [](server::DaemonOptions& o) { o.token = "sesame"; });
  Walk w;
  httplib::Client bare("127.0.0.1", t.d->port());
  auto res = bare.Get("/api/v1/jobs");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  w.answer("get /api/v1/jobs", res->status, res->get_header_value("Content-Type"), res->body, "no token");
  auto res2 = t.cli->Post("/api/v1/jobs", {{"Origin", "http://evil.example"}}, "{}", "application/json");
  ASSERT_TRUE(res2);
  EXPECT_EQ(res2->status, 403);
  w.answer("post /api/v1/jobs", res2->status, res2->get_header_value("Content-Type"), res2->body, "cross-site");
  const std::string auth = "Authorization: Bearer sesame\r\n";
  struct Case {
    const char* op;
    std::string request;
    int status;
  };
  const std::vector<Case> cases = {
      {"post /api/v1/jobs", "POST /api/v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\n" + auth +
                                "Content-Type: application/json\r\n\r\n", 411},
      {"get /api/v1/health", "GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n" + auth +
                                 "X-Long: " + std::string(9000, 'a') + "\r\n\r\n", 431},
      {"get /api/v1/health", "GET /api/v1/health HTTP/1.1\r\nHost: rebound.example\r\n" + auth +
                                 "Connection: close\r\n\r\n", 421},
  };
  for (const Case& c : cases) {
    const RawAnswer a = raw_request(t.d->port(), c.request);
    EXPECT_EQ(a.status, c.status) << a.body;
    w.answer(c.op, a.status, a.content_type, a.body, "raw " + std::to_string(c.status));
  }
}
