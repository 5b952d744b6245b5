// BoundedPool with real threads: what runs where, what is queued, what is
// refused when the queue is full, and what Shutdown does with the queue.
#include "server/bounded_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <memory>
#include <mutex>
#include <thread>
#include <set>

namespace vigil::server {
namespace {

// Jobs run on the pool's threads, never the caller's, at most `threads`
// at once; the queue beyond them is bounded and a job past it is refused.
TEST(BoundedPoolTest, RunsOnItsOwnThreadsAndRefusesBeyondTheQueue) {
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> running{0}, most{0}, started{0};
  std::mutex mu;
  std::set<std::thread::id> ids;
  // Declared after what its jobs use, so that it is destroyed first: its
  // threads are joined while the last job may still be leaving gate.wait()
  // (declared first, TSan caught the promise freed under that wait).
  BoundedPool pool(2, 3);
  auto job = [&] {
    {
      std::lock_guard lock(mu);
      ids.insert(std::this_thread::get_id());
    }
    const int now = ++running;
    int m = most.load();
    while (now > m && !most.compare_exchange_weak(m, now)) {
    }
    ++started;
    gate.wait();
    --running;
  };
  ASSERT_TRUE(pool.Submit(job));
  ASSERT_TRUE(pool.Submit(job));
  // Both threads busy before the queue is filled, so that what follows
  // counts the queue alone.
  while (started < 2) std::this_thread::yield();
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(pool.Submit(job)) << i;
  EXPECT_FALSE(pool.Submit(job)) << "a fourth waiting job was queued";
  release.set_value();
  while (started < 5) std::this_thread::yield();
  EXPECT_LE(most.load(), 2);
  std::lock_guard lock(mu);
  EXPECT_EQ(ids.count(std::this_thread::get_id()), 0u);
  EXPECT_LE(ids.size(), 2u);
}

// The queue counts what waits, not what runs; Shutdown drops what waits
// (destroying each closure unrun: what it holds is let go) and joins the
// threads after their current job; nothing is queued after it.
TEST(BoundedPoolTest, ShutdownDropsWhatWaitsAndFinishesWhatRuns) {
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> started{0}, finished{0};
  auto held = std::make_shared<int>(0);  // a queued closure holds a copy
  BoundedPool pool(1, 2);
  EXPECT_EQ(pool.threads(), 1);
  EXPECT_EQ(pool.queue_limit(), 2u);
  ASSERT_TRUE(pool.Submit([&] {
    ++started;
    gate.wait();
    ++finished;
  }));
  while (started < 1) std::this_thread::yield();
  EXPECT_EQ(pool.waiting(), 0u);
  for (int i = 0; i < 2; ++i) ASSERT_TRUE(pool.Submit([&, held] { ++started; })) << i;
  EXPECT_EQ(pool.waiting(), 2u);
  EXPECT_EQ(held.use_count(), 3);
  EXPECT_FALSE(pool.Submit([] {}));
  std::thread stopper([&] { pool.Shutdown(); });
  // Shutdown drops the queue at once; the running job holds the join.
  while (held.use_count() > 1) std::this_thread::yield();
  EXPECT_EQ(pool.waiting(), 0u);
  EXPECT_FALSE(pool.Submit([] {})) << "a job was queued during the shutdown";
  release.set_value();
  stopper.join();
  EXPECT_EQ(started.load(), 1) << "a queued job ran after the shutdown";
  EXPECT_EQ(finished.load(), 1) << "the running job was not finished";
  pool.Shutdown();  // again: nothing to do
}

}  // namespace
}  // namespace vigil::server
