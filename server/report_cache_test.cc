#include "server/report_cache.h"

#include <gtest/gtest.h>

namespace vigil::server {
namespace {

ReportCache::Key KeyOf(std::uint64_t seed) { return {1, 100, seed, AnalysisUnit::kTrial, Aggregate::kMedian}; }

ReportCache::Entry EntryOf(std::size_t bytes, std::int64_t done = 5) {
  ReportCache::Entry e;
  e.done = done;
  e.report.json = std::string(bytes, 'j');
  return e;
}

// Every distinct (bootstrap, seed) is a new entry: the cache must not grow
// with them beyond its byte budget.
TEST(ReportCacheTest, DistinctKeysStayWithinTheByteBudget) {
  const std::size_t cost = ReportCache::Cost(EntryOf(1000));
  ReportCache cache(10 * cost);
  for (std::uint64_t seed = 0; seed < 5000; ++seed) cache.Put(KeyOf(seed), EntryOf(1000));
  EXPECT_LE(cache.bytes(), cache.budget());
  EXPECT_EQ(cache.size(), 10u);
  // The last ten stayed; the first went.
  EXPECT_NE(cache.Find(KeyOf(4999)), nullptr);
  EXPECT_NE(cache.Find(KeyOf(4990)), nullptr);
  EXPECT_EQ(cache.Find(KeyOf(4989)), nullptr);
  EXPECT_EQ(cache.Find(KeyOf(0)), nullptr);
}

TEST(ReportCacheTest, EvictsTheLeastRecentlyUsed) {
  const std::size_t cost = ReportCache::Cost(EntryOf(100));
  ReportCache cache(3 * cost);
  cache.Put(KeyOf(1), EntryOf(100));
  cache.Put(KeyOf(2), EntryOf(100));
  cache.Put(KeyOf(3), EntryOf(100));
  ASSERT_NE(cache.Find(KeyOf(1)), nullptr);  // 1 is now the most recent
  cache.Put(KeyOf(4), EntryOf(100));         // 2 goes
  EXPECT_NE(cache.Find(KeyOf(1)), nullptr);
  EXPECT_EQ(cache.Find(KeyOf(2)), nullptr);
  EXPECT_NE(cache.Find(KeyOf(3)), nullptr);
  EXPECT_NE(cache.Find(KeyOf(4)), nullptr);
}

TEST(ReportCacheTest, ReplacingAnEntryChargesItsNewSizeAndOversizedEntriesAreNotKept) {
  ReportCache cache(ReportCache::Cost(EntryOf(5000)));
  cache.Put(KeyOf(1), EntryOf(10, 1));
  cache.Put(KeyOf(1), EntryOf(4000, 2));
  EXPECT_EQ(cache.size(), 1u);
  EXPECT_EQ(cache.bytes(), ReportCache::Cost(EntryOf(4000)));
  ASSERT_NE(cache.Find(KeyOf(1)), nullptr);
  EXPECT_EQ(cache.Find(KeyOf(1))->done, 2);
  // Larger than the whole budget: not kept, and nothing else is evicted
  // for it.
  cache.Put(KeyOf(2), EntryOf(6000));
  EXPECT_EQ(cache.Find(KeyOf(2)), nullptr);
  EXPECT_NE(cache.Find(KeyOf(1)), nullptr);
  // A budget of 0 keeps nothing.
  ReportCache none(0);
  none.Put(KeyOf(1), EntryOf(1));
  EXPECT_EQ(none.size(), 0u);
  EXPECT_EQ(none.bytes(), 0u);
}

}  // namespace
}  // namespace vigil::server
