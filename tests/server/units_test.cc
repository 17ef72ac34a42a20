// Unit tests of the pieces under the HTTP layer: event bus, SSE parser, store, argument parsing.
#include <gtest/gtest.h>

#include <filesystem>

#include "server/client.h"
#include "server/daemon.h"
#include "server/event_bus.h"
#include "server/job_store.h"
#include "tests/common/temp_dir.h"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace server;

TEST(EventBus, IdsIncreaseAndRingIsBounded) {
  EventBus bus(5, 100);
  for (int i = 0; i < 8; ++i) bus.publish("progress", i % 2 ? "a" : "b", {{"i", i}});
  EXPECT_EQ(bus.last_id(), 108);
  EXPECT_EQ(bus.oldest_id(), 104);
  auto all = bus.since(0);
  ASSERT_EQ(all.size(), 5u);
  for (size_t i = 1; i < all.size(); ++i) EXPECT_EQ(all[i].id, all[i - 1].id + 1);
  auto a = bus.since(104, "a");
  for (const auto& e : a) {
    EXPECT_EQ(e.job_id, "a");
    EXPECT_GT(e.id, 104);
    EXPECT_EQ(e.data["job_id"], "a");
  }
  EXPECT_EQ(a.size(), 2u);  // 106, 108
}

TEST(EventBus, WaitWakesOnPublishAndOnClose) {
  EventBus bus;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    bus.publish("state", "x", json::object());
  });
  auto evs = bus.wait_after(0, "x", std::chrono::seconds(5));
  t.join();
  ASSERT_EQ(evs.size(), 1u);
  auto t0 = std::chrono::steady_clock::now();
  std::thread c([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    bus.close();
  });
  EXPECT_TRUE(bus.wait_after(bus.last_id(), "", std::chrono::seconds(10)).empty());
  c.join();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(2));
}

TEST(SseParser, ParsesEventsAcrossChunks) {
  std::vector<SseParser::Message> got;
  SseParser p([&](const SseParser::Message& m) { got.push_back(m); });
  std::string s = "retry: 2000\n\n: keep-alive\n\nid: 7\nevent: state\ndata: {\"a\":1}\n\nid: 8\r\ndata: x\r\ndata: y\r\n\r\n";
  for (char c : s) p.feed(&c, 1);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].id, "7");
  EXPECT_EQ(got[0].event, "state");
  EXPECT_EQ(got[0].data, "{\"a\":1}");
  EXPECT_EQ(got[1].event, "message");
  EXPECT_EQ(got[1].data, "x\ny");
  EXPECT_EQ(p.last_id(), "8");
}

TEST(JobStore, PersistsAcrossReopen) {
  fs::path dir = demd_test::make_temp_dir("store");
  std::string db = (dir / "demd.sqlite").string();
  {
    JobStore s(db);
    JobRecord r;
    r.id = random_job_id();
    r.seq = s.next_seq();
    r.job = {{"scene", "box_settle"}};
    r.idempotency_key = "k1";
    r.created_at = now_unix();
    s.insert(r);
    s.modify(r.id, [](JobRecord& x) { x.state = JobState::kRunning; });
    JobRecord r2 = r;
    r2.id = random_job_id();
    r2.seq = s.next_seq();
    r2.idempotency_key = "";
    s.insert(r2);
    EXPECT_THROW(s.insert(r2), std::exception);
  }
  JobStore s(db);
  auto all = s.all();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].state, JobState::kRunning);
  EXPECT_EQ(all[0].job["scene"], "box_settle");
  EXPECT_TRUE(s.find_by_idempotency_key("k1").has_value());
  EXPECT_GT(s.next_seq(), all[1].seq);
  fs::remove_all(dir);
}

TEST(JobStore, RandomIdsAreHexAndDistinct) {
  std::set<std::string> ids;
  for (int i = 0; i < 1000; ++i) {
    std::string id = random_job_id();
    ASSERT_EQ(id.size(), 16u);
    ASSERT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos);
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 1000u);
}

TEST(DaemonArgs, ParsesEveryOption) {
  const char* argv[] = {"demd", "--listen", "0.0.0.0:9090", "--data", "/tmp/d", "--workers", "3",
                        "--threads-per-job=2", "--web", "/w", "--token-file", "/t",
                        "--max-body", "1000", "--max-queue", "7", "--max-particles", "99",
                        "--job-timeout-s", "1.5"};
  DaemonOptions o;
  EXPECT_EQ(parse_daemon_args(static_cast<int>(std::size(argv)), const_cast<char**>(argv), &o), "");
  EXPECT_EQ(o.host, "0.0.0.0");
  EXPECT_EQ(o.port, 9090);
  EXPECT_EQ(o.data_dir, "/tmp/d");
  EXPECT_EQ(o.workers, 3);
  EXPECT_EQ(o.threads_per_job, 2);
  EXPECT_EQ(o.web_dir, "/w");
  EXPECT_EQ(o.token_file, "/t");
  EXPECT_EQ(o.max_body, 1000u);
  EXPECT_EQ(o.max_queue, 7u);
  EXPECT_EQ(o.max_particles, 99);
  EXPECT_DOUBLE_EQ(o.job_timeout_s, 1.5);
  const char* bad[] = {"demd", "--workers", "zero"};
  EXPECT_NE(parse_daemon_args(3, const_cast<char**>(bad), &o), "");
  const char* unknown[] = {"demd", "--frobnicate"};
  EXPECT_NE(parse_daemon_args(2, const_cast<char**>(unknown), &o), "");
  EXPECT_TRUE(is_loopback("127.0.0.1"));
  EXPECT_TRUE(is_loopback("::1"));
  EXPECT_FALSE(is_loopback("0.0.0.0"));
}
