// Tests of api/output_thread: tasks run in the order posted, on another thread; post() blocks
// while the queue is full and goes on once the thread takes a task; drain() waits for them all;
// a failed task's exception reaches the caller once, by post() or drain(), and the tasks queued
// behind it are dropped; the destructor runs what is still queued.
#include "api/output_thread.h"

#include <atomic>
#include <chrono>
#include <future>
#include <stdexcept>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

using namespace std::chrono_literals;

TEST(OutputThread, RunsTasksInOrderOnAnotherThread) {
  api::OutputThread out(2);
  std::vector<int> order;  // touched by the output thread only until drain()
  std::thread::id where;
  for (int k = 0; k < 50; ++k)
    out.post([&, k] {
      order.push_back(k);
      where = std::this_thread::get_id();
    });
  out.drain();
  ASSERT_EQ(order.size(), 50u);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(order[k], k);
  EXPECT_NE(where, std::this_thread::get_id());
  EXPECT_FALSE(out.busy());
}

TEST(OutputThread, PostBlocksWhileMaxPendingTasksWait) {
  api::OutputThread out(1);
  std::promise<void> go, started;
  std::shared_future<void> gate = go.get_future().share();
  std::atomic<int> ran{0};
  out.post([&] {  // holds the thread
    started.set_value();
    gate.wait();
    ++ran;
  });
  started.get_future().wait();            // taken off the queue: one place free
  out.post([&] { ++ran; });               // waits behind it: the queue is full now
  auto third = std::async(std::launch::async, [&] { out.post([&] { ++ran; }); });
  EXPECT_EQ(third.wait_for(100ms), std::future_status::timeout);  // blocked
  EXPECT_TRUE(out.busy());
  go.set_value();
  third.get();
  out.drain();
  EXPECT_EQ(ran.load(), 3);
  EXPECT_GT(out.busy_s(), 0.05);  // the first task waited about 0.1 s
}

TEST(OutputThread, AFailedTaskFailsTheNextDrainOnceAndSkipsTheRest) {
  api::OutputThread out(4);
  std::atomic<int> ran{0};
  std::promise<void> go;
  std::shared_future<void> gate = go.get_future().share();
  out.post([&] { gate.wait(); ++ran; });
  out.post([] { throw std::runtime_error("bad frame"); });
  out.post([&] { ++ran; });  // after the failure: skipped
  go.set_value();
  try {
    out.drain();
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "bad frame");
  }
  EXPECT_EQ(ran.load(), 1);
  EXPECT_NO_THROW(out.drain());  // reported once
  out.post([&] { ++ran; });      // and the thread goes on with new tasks
  out.drain();
  EXPECT_EQ(ran.load(), 2);
}

// The tasks queued behind a failed one are dropped even when post() reports the failure (they
// may rely on the failed task's files: a frame listed after a missing one)
TEST(OutputThread, TasksQueuedBehindAFailedOneNeverRun) {
  for (int trial = 0; trial < 20; ++trial) {
    api::OutputThread out(2);
    std::atomic<int> ran{0};
    std::promise<void> go, started;
    std::shared_future<void> gate = go.get_future().share();
    out.post([&] {
      started.set_value();
      gate.wait();
      throw std::runtime_error("bad frame");
    });
    started.get_future().wait();
    out.post([&] { ++ran; });
    out.post([&] { ++ran; });  // the queue is full
    auto third = std::async(std::launch::async, [&] {
      try {
        out.post([&] { ++ran; });
        return false;
      } catch (const std::runtime_error&) {
        return true;
      }
    });
    go.set_value();
    EXPECT_TRUE(third.get());  // the blocked post() reports the failure and queues nothing
    out.drain();
    EXPECT_EQ(ran.load(), 0) << trial;
  }
}

TEST(OutputThread, PostAfterAFailedTaskRethrowsIt) {
  api::OutputThread out(2);
  out.post([] { throw std::out_of_range("first"); });
  while (out.busy()) std::this_thread::sleep_for(1ms);
  EXPECT_THROW(out.post([] {}), std::out_of_range);
  EXPECT_NO_THROW(out.drain());
}

TEST(OutputThread, DestructorRunsTheTasksStillQueued) {
  std::atomic<int> ran{0};
  {
    api::OutputThread out(8);
    for (int k = 0; k < 5; ++k)
      out.post([&] {
        std::this_thread::sleep_for(2ms);
        ++ran;
      });
  }
  EXPECT_EQ(ran.load(), 5);
  // a failure there is dropped (no exception leaves the destructor), and the tasks behind it too
  ran = 0;
  {
    std::promise<void> go;  // before the thread: it outlives the tasks that wait on it
    std::shared_future<void> gate = go.get_future().share();
    api::OutputThread out(8);
    out.post([&] { gate.wait(); ++ran; });  // all three are queued before the second fails
    out.post([] { throw std::runtime_error("bad frame"); });
    out.post([&] { ran += 100; });
    go.set_value();
  }
  EXPECT_EQ(ran.load(), 1);
}
