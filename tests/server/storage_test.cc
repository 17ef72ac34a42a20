// A full disk under the data folder: the daemon stays up, says so in health and in the errors of
// what it refuses (507), starts no job, and takes work again once there is space; a daemon
// started on a full disk serves what it has instead of aborting. The disk is a small tmpfs
// (mounting one needs root, as CI and the developers' machines run; the test skips elsewhere).
#include <sys/mount.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <thread>

#include "server/job_store.h"
#include "tests/server/test_daemon.h"

using namespace testing_server;
using nlohmann::json;

namespace {

struct SmallDisk {
  fs::path root = make_temp_dir("disk");
  fs::path mnt = root / "mnt";
  bool mounted = false;
  SmallDisk() {
    fs::create_directories(mnt);
    mounted = ::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=4m") == 0;
  }
  ~SmallDisk() {
    if (mounted) ::umount2(mnt.c_str(), MNT_DETACH);
    std::error_code ec;
    fs::remove_all(root, ec);
  }
  // Writes a filler file until the disk refuses more.
  void fill() {
    FILE* f = std::fopen((mnt / "filler").c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::string chunk(16384, 'x');
    while (std::fwrite(chunk.data(), 1, chunk.size(), f) == chunk.size() && std::fflush(f) == 0) {
    }
    std::fclose(f);
  }
  void unfill() { fs::remove(mnt / "filler"); }
};

json health(TestDaemon& t) {
  auto r = t.cli->Get("/api/v1/health");
  return r && r->status == 200 ? json::parse(r->body) : json();
}

bool wait_for(const std::function<bool()>& cond, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (cond()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

void tweak(server::DaemonOptions& o) {
  o.min_free_bytes = 1 << 20;
  o.storage_check_ms = 100;
}

}  // namespace

TEST(Storage, FullDiskRefusesNewWorkWithoutStoppingAndRecovers) {
  SmallDisk disk;
  if (!disk.mounted) GTEST_SKIP() << "cannot mount a tmpfs here (not root?)";
  FakeRunner fake;
  auto t = std::make_unique<TestDaemon>(fake.fn(), tweak, disk.mnt / "d");
  const std::string before = t->submit();
  ASSERT_EQ(t->wait_state(before, "terminal")["state"], "succeeded");
  EXPECT_EQ(health(*t)["status"], "ok");

  ASSERT_NO_FATAL_FAILURE(disk.fill());
  ASSERT_TRUE(wait_for([&] { return health(*t).value("status", "") == "degraded"; }));
  json h = health(*t);
  EXPECT_TRUE(h["storage"]["disk_full"].get<bool>()) << h.dump();
  EXPECT_NE(h["storage"]["detail"].get<std::string>().find("disk is full"), std::string::npos);
  json p = expect_problem(t->cli->Post("/api/v1/jobs", tiny_job().dump(), "application/json"), 507);
  EXPECT_NE(p.value("detail", "").find("bytes free"), std::string::npos) << p.dump();
  expect_problem(t->cli->Post("/api/v1/packings", "x,y,z,r\n0,0,0,1\n", "text/csv"), 507);
  expect_problem(t->cli->Post(("/api/v1/jobs/" + before + "/retry").c_str(), "", "application/json"), 507);
  // reads go on
  auto list = t->cli->Get("/api/v1/jobs");
  ASSERT_TRUE(list);
  EXPECT_EQ(list->status, 200);
  EXPECT_EQ(t->get_job(before)["state"], "succeeded");

  disk.unfill();
  ASSERT_TRUE(wait_for([&] { return health(*t).value("status", "") == "ok"; }));
  const std::string after = t->submit();
  EXPECT_EQ(t->wait_state(after, "terminal")["state"], "succeeded");

  // a daemon started while the disk is full serves its jobs and refuses new ones, then resumes
  t->dir.clear();  // keep the data folder for the restart
  t.reset();
  ASSERT_NO_FATAL_FAILURE(disk.fill());
  t = std::make_unique<TestDaemon>(fake.fn(), tweak, disk.mnt / "d");
  EXPECT_EQ(health(*t)["status"], "degraded");
  EXPECT_EQ(t->get_job(after)["state"], "succeeded");
  expect_problem(t->cli->Post("/api/v1/jobs", tiny_job().dump(), "application/json"), 507);
  disk.unfill();
  ASSERT_TRUE(wait_for([&] { return health(*t).value("status", "") == "ok"; }));
  const std::string third = t->submit();
  EXPECT_EQ(t->wait_state(third, "terminal")["state"], "succeeded");
}

// The store keeps a change the database refused and writes it once it can.
TEST(Storage, StoreKeepsRefusedChangesAndFlushesThem) {
  SmallDisk disk;
  if (!disk.mounted) GTEST_SKIP() << "cannot mount a tmpfs here (not root?)";
  const std::string db = (disk.mnt / "jobs.sqlite").string();
  server::JobRecord r;
  r.id = "0123456789abcdef";
  r.seq = 1;
  r.job = json{{"scene", "box_settle"}, {"pad", std::string(200000, 'p')}};
  {
    server::JobStore st(db);
    st.insert(r);
    ASSERT_NO_FATAL_FAILURE(disk.fill());
    // a record too large for what is left: the write is refused
    auto m = st.modify(r.id, [](server::JobRecord& x) {
      x.state = server::JobState::kFailed;
      x.error = std::string(300000, 'e');
    });
    ASSERT_TRUE(m);
    EXPECT_EQ(st.get(r.id)->state, server::JobState::kFailed);  // memory has it
    EXPECT_EQ(st.unsaved(), 1u);
    EXPECT_NE(st.fault(), "");
    EXPECT_TRUE(st.disk_full()) << st.fault();
    server::JobRecord other = r;
    other.id = "fedcba9876543210";
    other.seq = 2;
    EXPECT_THROW(st.insert(other), server::StorageError);
    EXPECT_FALSE(st.get(other.id));  // not half-stored
    EXPECT_FALSE(st.flush());
    disk.unfill();
    EXPECT_TRUE(st.flush());
    EXPECT_EQ(st.unsaved(), 0u);
    EXPECT_EQ(st.fault(), "");
  }
  server::JobStore again(db);
  ASSERT_TRUE(again.get(r.id));
  EXPECT_EQ(again.get(r.id)->state, server::JobState::kFailed);
  EXPECT_EQ(again.get(r.id)->error.size(), 300000u);
}
