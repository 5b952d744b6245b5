#include "server/worker_activity.h"

#include <gtest/gtest.h>

namespace vigil::server {
namespace {

TEST(WorkerActivityTest, CountsAndRatesOverTheWindow) {
  WorkerActivity a;
  EXPECT_EQ(a.Of(1, 0).done, 0);
  EXPECT_EQ(a.Of(1, 0).per_second, 0);
  // 100 results spread over 4 s: rated over those 4 s, not the 10 s window.
  for (int t = 0; t <= 4000; t += 1000) a.Stored(1, 20, 100000 + t);
  auto f = a.Of(1, 104000);
  EXPECT_EQ(f.done, 100);
  EXPECT_DOUBLE_EQ(f.per_second, 100 * 1000.0 / 4000);
  // Another worker's results are its own.
  a.Stored(2, 7, 104000);
  EXPECT_EQ(a.Of(1, 104000).done, 100);
  EXPECT_EQ(a.Of(2, 104000).done, 7);
  // Long after, nothing is recent: the rate falls to 0, the count stays.
  f = a.Of(1, 200000);
  EXPECT_EQ(f.done, 100);
  EXPECT_EQ(f.per_second, 0);
  a.Stored(1, 0, 200000);  // nothing stored: no sample
  EXPECT_EQ(a.Of(1, 200000).per_second, 0);
}

}  // namespace
}  // namespace vigil::server
