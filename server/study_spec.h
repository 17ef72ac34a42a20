// study_spec.h: a study's body (POST /api/v1/studies) expanded into its member jobs: the
// cartesian product of the grid, times each override (or the base alone), times the replicas.
// The structure of the body is checked here; each member job is validated by the caller
// (api::validate_job and the daemon's limits), which knows the daemon's configuration.
//
// Threads: pure functions, callable from any thread.
#pragma once
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace server {

// One problem of a study: of its body's structure (member < 0; pointer into the body, e.g.
// "/grid/~1params~1d50"), or of one member job (member >= 0, `varied` the values that member was
// given, pointer into the member job).
struct StudyProblem {
  int member = -1;
  nlohmann::json varied = nlohmann::json::object();
  std::string pointer;
  std::string message;
  nlohmann::json to_json() const;  // {"member", "varied", "where", "pointer", "message"}
};

// "members[3] (/params/wall_velocity=0.05, /params/seed=2)"
std::string member_label(int index, const nlohmann::json& given);

struct StudyPlan {
  struct Member {
    nlohmann::json job;    // the base with this member's values set (not yet validated)
    nlohmann::json given;  // pointer -> value: what this member's grid point, override and seed set
  };
  std::string name;
  int priority = 0;
  // The pointers the members differ in, in column order: the grid's (in the sorted order of a
  // JSON object's keys; the last varies fastest), then the overrides' (in order of first
  // appearance), then the replicas' pointer.
  std::vector<std::string> varied;
  std::string replica_pointer;  // "" when the study has no replicas
  std::vector<Member> members;  // grid point slowest, then override, then replica fastest
};

// The member count a body asks for (the product of the grid's list lengths, the overrides and
// the replicas), or 0 when its structure is bad; saturates rather than overflows.
double study_member_count(const nlohmann::json& body);

// Expands a study body. Problems with its structure are appended to *problems (the plan is then
// incomplete); so are members whose values cannot be set at their pointers. A body asking for
// more than `max_members` members sets *too_large and expands nothing.
StudyPlan expand_study(const nlohmann::json& body, size_t max_members,
                       std::vector<StudyProblem>* problems, bool* too_large);

// A JSON pointer's reference token escaped ("~" -> "~0", "/" -> "~1", RFC 6901).
std::string escape_pointer_token(const std::string& s);

}  // namespace server
