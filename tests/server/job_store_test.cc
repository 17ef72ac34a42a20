// The job store's studies (server/job_store.h): a study and its members are stored in one
// transaction, all or nothing, and found again after the database is reopened.
#include <gtest/gtest.h>

#include "server/job_store.h"
#include "tests/common/temp_dir.h"

using nlohmann::json;

namespace {

server::JobRecord job(const std::string& id, long long seq, const std::string& study) {
  server::JobRecord r;
  r.id = id;
  r.seq = seq;
  r.job = {{"scene", "box_settle"}};
  r.study_id = study;
  r.created_at = 1;
  return r;
}

server::StudyRecord study(const std::string& id, long long seq, std::vector<std::string> jobs) {
  server::StudyRecord s;
  s.id = id;
  s.seq = seq;
  s.name = "s" + id;
  s.varied = {"/params/seed"};
  s.replica_pointer = "/params/seed";
  for (size_t k = 0; k < jobs.size(); ++k) s.members.push_back({jobs[k], {{"/params/seed", k + 1}}});
  s.spec = {{"base", {{"scene", "box_settle"}}}, {"replicas", jobs.size()}};
  return s;
}

}  // namespace

TEST(JobStoreStudies, StoredTogetherAndFoundAfterReopen) {
  const auto dir = demd_test::make_temp_dir("store_studies");
  const std::string db = (dir / "demd.sqlite").string();
  {
    server::JobStore st(db);
    st.insert_study(study("s1", st.next_study_seq(), {"a", "b"}), {job("a", 1, "s1"), job("b", 2, "s1")});
    st.insert_study(study("s2", st.next_study_seq(), {"c"}), {job("c", 3, "s2")});
  }
  server::JobStore st(db);
  const auto s1 = st.get_study("s1");
  ASSERT_TRUE(s1);
  EXPECT_EQ(s1->name, "ss1");
  ASSERT_EQ(s1->members.size(), 2u);
  EXPECT_EQ(s1->members[1].job_id, "b");
  EXPECT_EQ(s1->members[1].varied, json({{"/params/seed", 2}}));
  EXPECT_EQ(s1->replica_pointer, "/params/seed");
  EXPECT_EQ(s1->spec["replicas"], 2);
  EXPECT_EQ(st.get("b")->study_id, "s1");
  EXPECT_EQ(st.get("b")->to_api_json()["study_id"], "s1");
  EXPECT_TRUE(st.get("a")->to_api_json().contains("study_id"));
  bool more = true;
  const auto list = st.list_studies(0, 10, &more);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].id, "s2");  // newest first
  EXPECT_FALSE(more);
  EXPECT_EQ(st.list_studies(0, 1, &more).size(), 1u);
  EXPECT_TRUE(more);
  EXPECT_EQ(st.list_studies(list[0].seq, 10, &more)[0].id, "s1");  // the page after s2
  EXPECT_GT(st.next_study_seq(), list[0].seq);
  const auto states = st.states(s1->members);
  ASSERT_EQ(states.size(), 2u);
  EXPECT_EQ(*states[0], server::JobState::kQueued);
  EXPECT_FALSE(st.states({{"gone", {}}})[0].has_value());
  demd_test::remove_temp_dir(dir);
}

// A member the database refuses (here its seq repeats a stored job's, against the UNIQUE
// constraint) rolls back the whole study: neither the members before it nor the study remain,
// in memory or on disk.
TEST(JobStoreStudies, ARefusedMemberStoresNothing) {
  const auto dir = demd_test::make_temp_dir("store_atomic");
  const std::string db = (dir / "demd.sqlite").string();
  {
    server::JobStore st(db);
    st.insert(job("x", 5, ""));
    EXPECT_THROW(st.insert_study(study("s1", 1, {"a", "b", "c"}),
                                 {job("a", 6, "s1"), job("b", 5, "s1"), job("c", 7, "s1")}),
                 server::StorageError);
    EXPECT_FALSE(st.get("a"));
    EXPECT_FALSE(st.get_study("s1"));
    // the store goes on: a good study after it is stored
    st.insert_study(study("s2", 2, {"d"}), {job("d", 8, "s2")});
  }
  server::JobStore st(db);
  EXPECT_FALSE(st.get("a"));
  EXPECT_FALSE(st.get("b"));
  EXPECT_FALSE(st.get_study("s1"));
  EXPECT_TRUE(st.get_study("s2"));
  EXPECT_TRUE(st.get("d"));
  EXPECT_EQ(st.all().size(), 2u);  // x and d
  demd_test::remove_temp_dir(dir);
}

// Writes inside a Batch (modify without waiting for the disk, an insert that does wait) are all
// in the database once the batch has ended, and the database is back to synchronous=FULL.
TEST(JobStoreStudies, BatchedWritesAreStored) {
  const auto dir = demd_test::make_temp_dir("store_batch");
  const std::string db = (dir / "demd.sqlite").string();
  {
    server::JobStore st(db);
    for (int k = 0; k < 50; ++k) st.insert(job("j" + std::to_string(k), k + 1, ""));
    {
      server::JobStore::Batch outer(st);
      server::JobStore::Batch inner(st);  // nested
      for (int k = 0; k < 50; ++k)
        st.modify("j" + std::to_string(k), [](server::JobRecord& r) { r.state = server::JobState::kCancelled; });
      st.insert(job("late", 100, ""));
    }
    EXPECT_TRUE(st.fault().empty()) << st.fault();
  }
  server::JobStore st(db);
  EXPECT_EQ(st.count_by_state()[server::JobState::kCancelled], 50u);
  EXPECT_TRUE(st.get("late"));
  demd_test::remove_temp_dir(dir);
}

TEST(JobStore, AJobStoredWithoutANameOrTagsReadsAsHavingNone) {
  // a database written before jobs had names and tags: its jobs' normalised job has neither
  const auto dir = demd_test::make_temp_dir("store_names");
  const std::string db = (dir / "demd.sqlite").string();
  {
    server::JobStore st(db);
    st.insert(job("00000000000000a1", 1, ""));
    server::JobRecord named = job("00000000000000a2", 2, "");
    named.job["name"] = "run A";
    named.job["tags"] = json::array({"x"});
    st.insert(named);
  }
  server::JobStore st(db);
  const json old = st.get("00000000000000a1")->to_api_json();
  EXPECT_EQ(old["name"], "");
  EXPECT_EQ(old["tags"], json::array());
  const json a = st.get("00000000000000a2")->to_api_json();
  EXPECT_EQ(a["name"], "run A");
  EXPECT_EQ(a["tags"], json::array({"x"}));
  bool more = false;
  auto tagged = st.list(std::nullopt, 0, 10, &more, [](const server::JobRecord& r) { return r.job.contains("tags"); });
  ASSERT_EQ(tagged.size(), 1u);
  EXPECT_EQ(tagged[0].id, "00000000000000a2");
}
