// study_spec.cc: see study_spec.h.
#include "server/study_spec.h"

#include <algorithm>
#include <set>

namespace server {

using nlohmann::json;

json StudyProblem::to_json() const {
  json j{{"pointer", pointer}, {"message", message}};
  if (member >= 0) {
    j["member"] = member;
    j["varied"] = varied;
    j["where"] = member_label(member, varied);
  }
  return j;
}

std::string member_label(int index, const json& given) {
  std::string s = "members[" + std::to_string(index) + "]";
  if (!given.is_object() || given.empty()) return s;
  std::string list;
  for (const auto& [ptr, v] : given.items()) list += (list.empty() ? "" : ", ") + ptr + "=" + v.dump();
  return s + " (" + list + ")";
}

std::string escape_pointer_token(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

namespace {

constexpr const char* kKeys[] = {"name", "base", "grid", "overrides", "replicas", "priority"};

// A pointer a study may vary: a valid RFC 6901 pointer into the job, not the whole job and not
// the daemon's "priority" (a study sets its members' priority at the top level).
std::string pointer_problem(const std::string& p) {
  if (p.empty() || p[0] != '/') return "a JSON pointer into the job starts with \"/\" (e.g. \"/params/seed\")";
  try {
    json::json_pointer jp(p);
    (void)jp;
  } catch (const std::exception&) {
    return "not a valid JSON pointer (RFC 6901: \"~\" must be written \"~0\", \"/\" in a name \"~1\")";
  }
  if (p == "/priority" || p.rfind("/priority/", 0) == 0)
    return "the members' priority is the study's \"priority\", not a varied value";
  return "";
}

struct Replicas {
  std::string pointer;
  std::vector<json> seeds;
};

}  // namespace

double study_member_count(const json& body) {
  if (!body.is_object()) return 0;
  double n = 1;
  if (auto g = body.find("grid"); g != body.end() && g->is_object()) {
    for (const auto& [k, v] : g->items()) n *= v.is_array() ? static_cast<double>(v.size()) : 0.0;
  }
  if (auto o = body.find("overrides"); o != body.end() && o->is_array() && !o->empty())
    n *= static_cast<double>(o->size());
  if (auto r = body.find("replicas"); r != body.end()) {
    if (r->is_number_integer()) n *= static_cast<double>(std::max<long long>(0, r->get<long long>()));
    else if (r->is_object() && r->contains("seeds") && (*r)["seeds"].is_array())
      n *= static_cast<double>((*r)["seeds"].size());
    else if (r->is_object() && r->contains("count") && (*r)["count"].is_number_integer())
      n *= static_cast<double>(std::max<long long>(0, (*r)["count"].get<long long>()));
  }
  return std::min(n, 1e18);
}

StudyPlan expand_study(const json& body, size_t max_members, std::vector<StudyProblem>* problems,
                       bool* too_large) {
  StudyPlan plan;
  *too_large = false;
  const size_t before = problems->size();
  auto bad = [&](const std::string& pointer, const std::string& message) {
    problems->push_back({-1, json::object(), pointer, message});
  };
  if (!body.is_object()) {
    bad("", "a study is a JSON object {\"base\", \"grid\", \"overrides\", \"replicas\", ...}");
    return plan;
  }
  for (const auto& [k, v] : body.items()) {
    if (std::find(std::begin(kKeys), std::end(kKeys), k) == std::end(kKeys))
      bad("/" + escape_pointer_token(k),
          "unknown field; a study has name, base, grid, overrides, replicas, priority");
  }
  if (auto n = body.find("name"); n != body.end()) {
    if (!n->is_string() || n->get<std::string>().size() > 200) bad("/name", "a string of at most 200 characters");
    else plan.name = n->get<std::string>();
  }
  const auto base = body.find("base");
  if (base == body.end() || !base->is_object()) bad("/base", "the base job, a JSON object, is required");
  // priority: the study's, else the base job's, else 0 (as POST /api/v1/jobs)
  const json* prio = body.contains("priority") ? &body["priority"]
                     : base != body.end() && base->is_object() && base->contains("priority") ? &(*base)["priority"]
                                                                                            : nullptr;
  if (prio) {
    if (!prio->is_number_integer() || prio->get<long long>() < -1000 || prio->get<long long>() > 1000)
      bad(body.contains("priority") ? "/priority" : "/base/priority",
          "priority must be an integer from -1000 to 1000 (higher runs first; default 0)");
    else plan.priority = prio->get<int>();
  }

  // the grid: pointer -> non-empty list of values
  std::vector<std::pair<std::string, std::vector<json>>> grid;
  if (auto g = body.find("grid"); g != body.end()) {
    if (!g->is_object()) bad("/grid", "an object: JSON pointer -> list of values");
    else {
      for (const auto& [ptr, vals] : g->items()) {
        const std::string where = "/grid/" + escape_pointer_token(ptr);
        if (std::string e = pointer_problem(ptr); !e.empty()) bad(where, e);
        else if (!vals.is_array() || vals.empty()) bad(where, "a non-empty list of values");
        else grid.emplace_back(ptr, vals.get<std::vector<json>>());
      }
    }
  }
  // the overrides: a list of objects pointer -> value
  std::vector<json> overrides;
  if (auto o = body.find("overrides"); o != body.end()) {
    if (!o->is_array() || o->empty()) bad("/overrides", "a non-empty list of objects (JSON pointer -> value)");
    else {
      for (size_t i = 0; i < o->size(); ++i) {
        const json& ov = (*o)[i];
        const std::string where = "/overrides/" + std::to_string(i);
        if (!ov.is_object()) {
          bad(where, "an object: JSON pointer -> value");
          continue;
        }
        for (const auto& [ptr, v] : ov.items()) {
          if (std::string e = pointer_problem(ptr); !e.empty()) bad(where + "/" + escape_pointer_token(ptr), e);
        }
        overrides.push_back(ov);
      }
    }
  }
  // the replicas: N (seeds 1..N at /params/seed) or {"pointer", "seeds" | "count"}
  Replicas reps;
  if (auto r = body.find("replicas"); r != body.end()) {
    reps.pointer = "/params/seed";
    long long count = 0;
    if (r->is_number_integer()) {
      count = r->get<long long>();
      if (count < 1) bad("/replicas", "a count of at least 1, or {\"pointer\", \"seeds\" or \"count\"}");
    } else if (r->is_object()) {
      for (const auto& [k, v] : r->items()) {
        if (k != "pointer" && k != "seeds" && k != "count")
          bad("/replicas/" + escape_pointer_token(k), "unknown field; replicas have pointer, seeds, count");
      }
      if (r->contains("pointer")) {
        const json& p = (*r)["pointer"];
        std::string e = p.is_string() ? pointer_problem(p.get<std::string>()) : "a JSON pointer string";
        if (!e.empty()) bad("/replicas/pointer", e);
        else reps.pointer = p.get<std::string>();
      }
      const bool has_seeds = r->contains("seeds"), has_count = r->contains("count");
      if (has_seeds == has_count) {
        bad("/replicas", "give either \"seeds\" (a list of values) or \"count\" (seeds 1..count)");
      } else if (has_seeds) {
        const json& s = (*r)["seeds"];
        if (!s.is_array() || s.empty()) bad("/replicas/seeds", "a non-empty list of seed values");
        else {
          std::set<std::string> seen;
          for (size_t i = 0; i < s.size(); ++i) {
            if (!seen.insert(s[i].dump()).second)
              bad("/replicas/seeds/" + std::to_string(i), "repeats seed " + s[i].dump() + " (replicas would be identical)");
          }
          reps.seeds = s.get<std::vector<json>>();
        }
      } else {
        const json& c = (*r)["count"];
        if (!c.is_number_integer() || c.get<long long>() < 1) bad("/replicas/count", "an integer of at least 1");
        else count = c.get<long long>();
      }
    } else {
      bad("/replicas", "a count of at least 1, or {\"pointer\", \"seeds\" or \"count\"}");
    }
    if (reps.seeds.empty() && count >= 1 && static_cast<size_t>(count) <= max_members) {
      for (long long s = 1; s <= count; ++s) reps.seeds.emplace_back(s);
    }
    for (const auto& [ptr, vals] : grid) {
      if (ptr == reps.pointer)
        bad("/grid/" + escape_pointer_token(ptr), "is the replicas' pointer; vary it through \"replicas\" only");
    }
    for (size_t i = 0; i < overrides.size(); ++i) {
      if (overrides[i].contains(reps.pointer))
        bad("/overrides/" + std::to_string(i) + "/" + escape_pointer_token(reps.pointer),
            "is the replicas' pointer; vary it through \"replicas\" only");
    }
  }
  const double count = study_member_count(body);
  if (count > static_cast<double>(max_members)) {
    *too_large = true;
    return plan;
  }
  if (problems->size() != before) return plan;

  // the varied pointers, in column order
  for (const auto& [ptr, vals] : grid) plan.varied.push_back(ptr);
  for (const json& ov : overrides) {
    for (const auto& [ptr, v] : ov.items()) {
      if (std::find(plan.varied.begin(), plan.varied.end(), ptr) == plan.varied.end()) plan.varied.push_back(ptr);
    }
  }
  if (!reps.pointer.empty()) {
    plan.replica_pointer = reps.pointer;
    plan.varied.push_back(reps.pointer);
  }
  if (overrides.empty()) overrides.push_back(json::object());
  if (reps.seeds.empty()) reps.seeds.push_back(nullptr);  // one member per point, no seed set

  // the cartesian product: the grid's last pointer varies fastest, then each override, then
  // each replica (the fastest of all)
  size_t points = 1;
  for (const auto& g : grid) points *= g.second.size();
  json base_job = (*base);
  base_job.erase("priority");
  for (size_t p = 0; p < points; ++p) {
    json given = json::object();
    size_t rest = p;
    std::vector<std::pair<std::string, json>> values;
    for (size_t g = grid.size(); g-- > 0;) {
      const auto& vals = grid[g].second;
      values.emplace_back(grid[g].first, vals[rest % vals.size()]);
      rest /= vals.size();
    }
    std::reverse(values.begin(), values.end());
    for (const json& ov : overrides) {
      for (const json& seed : reps.seeds) {
        StudyPlan::Member m;
        m.job = base_job;
        auto set = [&](const std::string& ptr, const json& v) {
          m.given[ptr] = v;
          try {
            m.job[json::json_pointer(ptr)] = v;
          } catch (const std::exception&) {
            problems->push_back({static_cast<int>(plan.members.size()), json::object(), ptr,
                                 "cannot be set: a part of the path is not an object in the base job"});
          }
        };
        for (const auto& [ptr, v] : values) set(ptr, v);
        for (const auto& [ptr, v] : ov.items()) set(ptr, v);
        if (!seed.is_null()) set(reps.pointer, seed);
        if (m.given.is_null()) m.given = json::object();
        for (size_t k = before; k < problems->size(); ++k) {
          if ((*problems)[k].member == static_cast<int>(plan.members.size())) (*problems)[k].varied = m.given;
        }
        plan.members.push_back(std::move(m));
      }
    }
  }
  return plan;
}

}  // namespace server
