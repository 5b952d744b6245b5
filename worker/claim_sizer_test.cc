// ClaimSizer alone: the speed it measures and the claims it sizes from it.
#include "worker/claim_sizer.h"

#include <gtest/gtest.h>

namespace vigil::worker {
namespace {

using namespace std::chrono_literals;

TEST(ClaimSizerTest, BeforeAnyTrialRanItClaimsTheBatchBelowOneTrialPerThread) {
  const ClaimSizer s(/*threads=*/3, /*batch=*/5, /*queue_ahead=*/10s);
  EXPECT_EQ(s.TrialsPerSecond(), 0);
  EXPECT_EQ(s.LowWater(), 3u);
  EXPECT_EQ(s.ClaimSize(0), 5);
  EXPECT_EQ(s.ClaimSize(2), 5);
}

TEST(ClaimSizerTest, WithoutQueueAheadTheSpeedChangesNothing) {
  ClaimSizer s(/*threads=*/2, /*batch=*/4, /*queue_ahead=*/0ms);
  s.Ran(0.01);
  EXPECT_EQ(s.TrialsPerSecond(), 200);
  EXPECT_EQ(s.LowWater(), 2u);
  EXPECT_EQ(s.ClaimSize(0), 4);
}

TEST(ClaimSizerTest, KeepsQueueAheadsWorthAndClaimsWhenHalfIsLeft) {
  ClaimSizer s(/*threads=*/2, /*batch=*/4, /*queue_ahead=*/10s);
  s.Ran(0.5);  // two threads of half a second: 4 trials a second
  EXPECT_DOUBLE_EQ(s.TrialsPerSecond(), 4);
  EXPECT_EQ(s.LowWater(), 20u);      // half of 10 s of work
  EXPECT_EQ(s.ClaimSize(0), 40);     // all of it
  EXPECT_EQ(s.ClaimSize(30), 10);    // what is missing
  EXPECT_EQ(s.ClaimSize(38), 4);     // never less than the batch
}

TEST(ClaimSizerTest, TheMeanFollowsTheTrialsByATenth) {
  ClaimSizer s(/*threads=*/1, /*batch=*/1, /*queue_ahead=*/1s);
  s.Ran(1.0);
  s.Ran(2.0);  // 0.9 * 1 + 0.1 * 2
  EXPECT_DOUBLE_EQ(s.TrialsPerSecond(), 1 / 1.1);
}

TEST(ClaimSizerTest, FastTrialsAreCappedAtTenThousand) {
  ClaimSizer s(/*threads=*/8, /*batch=*/4, /*queue_ahead=*/3600s);
  s.Ran(1e-6);
  EXPECT_EQ(s.ClaimSize(0), 10000);
  EXPECT_EQ(s.LowWater(), 10000u);
}

}  // namespace
}  // namespace vigil::worker
