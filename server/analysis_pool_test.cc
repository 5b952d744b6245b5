#include "server/analysis_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <future>
#include <set>

namespace vigil::server {
namespace {

// Jobs run on the pool's threads, never the caller's, at most `threads`
// at once; the queue beyond them is bounded and a job past it is refused.
TEST(AnalysisPoolTest, RunsOnItsOwnThreadsAndRefusesBeyondTheQueue) {
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<int> running{0}, most{0}, started{0};
  std::mutex mu;
  std::set<std::thread::id> ids;
  // Declared after what its jobs use, so that it is destroyed first: its
  // threads are joined while the last job may still be leaving gate.wait()
  // (declared first, TSan caught the promise freed under that wait).
  AnalysisPool pool(2, 3);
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

}  // namespace
}  // namespace vigil::server
