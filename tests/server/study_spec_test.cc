// A study's body expanded into members (server/study_spec.h): the order of the cartesian
// product, the varied pointers, replicas, and every structural problem named by its pointer.
#include <gtest/gtest.h>

#include "server/study_spec.h"

using nlohmann::json;
using server::StudyPlan;
using server::StudyProblem;

namespace {

json base() { return {{"scene", "earth_pressure"}, {"params", {{"d50", 0.01}}}}; }

StudyPlan expand(const json& body, std::vector<StudyProblem>* probs, bool* too_large,
                 size_t max_members = 1000) {
  return server::expand_study(body, max_members, probs, too_large);
}

}  // namespace

TEST(StudySpec, GridTimesOverridesTimesReplicas) {
  const json body = {{"name", "speeds"},
                     {"priority", 5},
                     {"base", base()},
                     {"grid", {{"/params/wall_velocity", {0.1, 0.2, 0.3}}, {"/numerics/dt_safety", {0.5, 0.6}}}},
                     {"overrides", {json::object(), {{"/params/d50", 0.02}}}},
                     {"replicas", 2}};
  EXPECT_EQ(server::study_member_count(body), 24.0);
  std::vector<StudyProblem> probs;
  bool too_large = true;
  StudyPlan p = expand(body, &probs, &too_large);
  ASSERT_TRUE(probs.empty()) << probs[0].message;
  EXPECT_FALSE(too_large);
  EXPECT_EQ(p.name, "speeds");
  EXPECT_EQ(p.priority, 5);
  EXPECT_EQ(p.replica_pointer, "/params/seed");
  // the grid's pointers in key order, the overrides', then the seed
  EXPECT_EQ(p.varied, (std::vector<std::string>{"/numerics/dt_safety", "/params/wall_velocity",
                                                "/params/d50", "/params/seed"}));
  ASSERT_EQ(p.members.size(), 24u);
  // the seed fastest, then the override, then the grid's last pointer
  EXPECT_EQ(p.members[0].given, json({{"/numerics/dt_safety", 0.5}, {"/params/wall_velocity", 0.1}, {"/params/seed", 1}}));
  EXPECT_EQ(p.members[1].given["/params/seed"], 2);
  EXPECT_EQ(p.members[2].given["/params/d50"], 0.02);
  EXPECT_EQ(p.members[2].given["/params/seed"], 1);
  EXPECT_EQ(p.members[4].given["/params/wall_velocity"], 0.2);
  EXPECT_EQ(p.members[12].given["/numerics/dt_safety"], 0.6);
  EXPECT_EQ(p.members[23].given, json({{"/numerics/dt_safety", 0.6}, {"/params/wall_velocity", 0.3},
                                       {"/params/d50", 0.02}, {"/params/seed", 2}}));
  // the values are set in the job, the base's others kept
  const json& j = p.members[23].job;
  EXPECT_EQ(j["params"]["wall_velocity"], 0.3);
  EXPECT_EQ(j["params"]["seed"], 2);
  EXPECT_EQ(j["params"]["d50"], 0.02);
  EXPECT_EQ(j["numerics"]["dt_safety"], 0.6);
  EXPECT_EQ(j["scene"], "earth_pressure");
  EXPECT_EQ(p.members[0].job["params"]["d50"], 0.01);
  EXPECT_EQ(server::member_label(23, p.members[23].given),
            "members[23] (/numerics/dt_safety=0.6, /params/d50=0.02, /params/seed=2, /params/wall_velocity=0.3)");
}

TEST(StudySpec, ReplicasWithTheirOwnPointerAndSeeds) {
  std::vector<StudyProblem> probs;
  bool too_large = false;
  StudyPlan p = expand({{"base", base()}, {"replicas", {{"pointer", "/params/packing_seed"}, {"seeds", {7, 9}}}}},
                       &probs, &too_large);
  ASSERT_TRUE(probs.empty());
  ASSERT_EQ(p.members.size(), 2u);
  EXPECT_EQ(p.replica_pointer, "/params/packing_seed");
  EXPECT_EQ(p.members[1].job["params"]["packing_seed"], 9);
  // no grid, overrides or replicas: the base alone, one member, nothing varied
  StudyPlan one = expand({{"base", base()}}, &probs, &too_large);
  ASSERT_EQ(one.members.size(), 1u);
  EXPECT_TRUE(one.varied.empty());
  EXPECT_EQ(one.members[0].given, json::object());
  EXPECT_EQ(one.members[0].job, base());
}

TEST(StudySpec, EveryStructuralProblemIsNamed) {
  const json body = {{"base", base()},
                     {"colour", "red"},
                     {"priority", 5000},
                     {"grid", {{"params/d50", {1}}, {"/params/count", json::array()}, {"/params/seed", {1, 2}}, {"/a~2", {1}}}},
                     {"overrides", {{{"/priority", 3}}, 4}},
                     {"replicas", {{"seeds", {1, 1}}, {"count", 2}}}};
  std::vector<StudyProblem> probs;
  bool too_large = false;
  expand(body, &probs, &too_large);
  std::set<std::string> at;
  for (const auto& q : probs) {
    EXPECT_EQ(q.member, -1);
    at.insert(q.pointer);
  }
  for (const char* want : {"/colour", "/priority", "/grid/params~1d50", "/grid/~1params~1count",
                           "/grid/~1params~1seed", "/grid/~1a~02", "/overrides/0/~1priority",
                           "/overrides/1", "/replicas"}) {
    EXPECT_TRUE(at.count(want)) << want << " not named; got " << json(at).dump();
  }
  probs.clear();
  expand({{"grid", {{"/params/d50", {1}}}}}, &probs, &too_large);
  ASSERT_EQ(probs.size(), 1u);
  EXPECT_EQ(probs[0].pointer, "/base");
  probs.clear();
  expand({{"base", base()}, {"replicas", {{"seeds", {1, 2, 1}}}}}, &probs, &too_large);
  ASSERT_EQ(probs.size(), 1u);
  EXPECT_EQ(probs[0].pointer, "/replicas/seeds/2");
}

TEST(StudySpec, TooManyMembersExpandsNothing) {
  std::vector<StudyProblem> probs;
  bool too_large = false;
  const json body = {{"base", base()}, {"grid", {{"/params/d50", {1, 2, 3, 4}}}}, {"replicas", 3}};
  StudyPlan p = expand(body, &probs, &too_large, 11);
  EXPECT_TRUE(too_large);
  EXPECT_TRUE(p.members.empty());
  p = expand(body, &probs, &too_large, 12);
  EXPECT_FALSE(too_large);
  EXPECT_EQ(p.members.size(), 12u);
  // a count far past the limit is not built first
  p = expand({{"base", base()}, {"replicas", 2000000000}}, &probs, &too_large, 1000);
  EXPECT_TRUE(too_large);
}

TEST(StudySpec, AValueThatCannotBeSetIsAMemberProblem) {
  std::vector<StudyProblem> probs;
  bool too_large = false;
  // /params/d50 is a number in the base: /params/d50/x cannot be set
  expand({{"base", base()}, {"grid", {{"/params/d50/x", {1, 2}}}}}, &probs, &too_large);
  ASSERT_EQ(probs.size(), 2u);
  EXPECT_EQ(probs[1].member, 1);
  EXPECT_EQ(probs[1].pointer, "/params/d50/x");
  EXPECT_EQ(probs[1].varied, json({{"/params/d50/x", 2}}));
  EXPECT_EQ(probs[1].to_json()["where"], "members[1] (/params/d50/x=2)");
}
