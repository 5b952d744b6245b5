// LeaseBook alone: what it holds in each state, what a claim of a trial held
// already changes, and what a heartbeat's answer does to queued and running
// trials.
#include "worker/lease_book.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace vigil::worker {
namespace {

QueuedTrial Trial(std::int64_t index, int attempt = 1, bool telemetry = false) {
  return QueuedTrial{1, index, attempt, telemetry, nullptr};
}

// Held() as (index, attempt) pairs, sorted.
std::vector<std::pair<std::int64_t, int>> HeldOf(const LeaseBook& book) {
  std::vector<std::pair<std::int64_t, int>> out;
  for (const Lease& l : book.Held()) out.emplace_back(l.index, l.attempt);
  std::sort(out.begin(), out.end());
  return out;
}

TEST(LeaseBookTest, HoldsEveryTrialFromClaimToAcknowledgement) {
  LeaseBook book;
  EXPECT_EQ(book.Add({Trial(0), Trial(1), Trial(2)}), 3);
  QueuedTrial t;
  RunningTrial r;
  ASSERT_TRUE(book.Start(false, &t, &r));
  EXPECT_EQ(t.index, 0);  // in claim order
  EXPECT_EQ(book.queued(), 2u);
  EXPECT_EQ(book.running(), 1u);
  EXPECT_EQ(HeldOf(book), (std::vector<std::pair<std::int64_t, int>>{{0, 1}, {1, 1}, {2, 1}}));
  EXPECT_EQ(book.Finish({1, 0}).attempt, 1);
  book.Unreported({1, 0}, 1);
  EXPECT_EQ(book.running(), 0u);
  EXPECT_EQ(HeldOf(book).size(), 3u) << "a result not yet acknowledged is still held";
  book.Acknowledged({{1, 0}});
  EXPECT_EQ(HeldOf(book), (std::vector<std::pair<std::int64_t, int>>{{1, 1}, {2, 1}}));
}

TEST(LeaseBookTest, ATrialClaimedAgainKeepsItsPlaceAndTakesTheNewAttempt) {
  LeaseBook book;
  book.Add({Trial(0), Trial(1), Trial(2)});
  QueuedTrial t;
  RunningTrial r;
  book.Start(false, &t, &r);  // 0 runs
  book.Start(false, &t, &r);  // 1 runs...
  book.Finish({1, 1});
  book.Unreported({1, 1}, 1);  // ...and waits to be acknowledged
  // All three leased again (their old leases expired), and a new one.
  EXPECT_EQ(book.Add({Trial(0, 2), Trial(1, 2), Trial(2, 2), Trial(3, 2)}), 1);
  EXPECT_EQ(HeldOf(book), (std::vector<std::pair<std::int64_t, int>>{{0, 2}, {1, 2}, {2, 2}, {3, 2}}));
  EXPECT_EQ(book.queued(), 2u);
  EXPECT_EQ(book.Finish({1, 0}).attempt, 2) << "the running trial's result settles the new lease";
}

TEST(LeaseBookTest, AHeartbeatDropsLostQueuedTrialsOfThatAttemptOnly) {
  LeaseBook book;
  book.Add({Trial(0), Trial(1), Trial(2, 2), Trial(3)});
  QueuedTrial t;
  RunningTrial r;
  book.Start(false, &t, &r);  // 0 runs
  // 0 runs (kept), 1 is lost (any attempt), 2 lost only as attempt 1 (kept).
  EXPECT_EQ(book.DropLost({{1, 0, 1}, {1, 1, 0}, {1, 2, 1}}), 1);
  EXPECT_EQ(HeldOf(book), (std::vector<std::pair<std::int64_t, int>>{{0, 1}, {2, 2}, {3, 1}}));
}

TEST(LeaseBookTest, ACancelStopsTheRunningTrialAndMarksItCancelled) {
  LeaseBook book;
  book.Add({Trial(0), Trial(1)});
  QueuedTrial t;
  RunningTrial r;
  book.Start(false, &t, &r);
  book.Cancel({{1, 0, 1}, {1, 1, 1}});  // 1 is queued: a cancel is for running trials
  EXPECT_TRUE(r.control->stop);
  EXPECT_TRUE(book.cancelled({1, 0}));
  EXPECT_FALSE(book.cancelled({1, 1}));
  EXPECT_EQ(book.queued(), 1u);
}

TEST(LeaseBookTest, AWatchMarksRunningTrialsAndStopsOnlyABareOne) {
  LeaseBook book;
  book.Add({Trial(0), Trial(1), Trial(2), Trial(3, 1, /*telemetry=*/true)});
  QueuedTrial t;
  RunningTrial bare, sunk;
  book.Start(false, &t, &bare);
  book.SetBare({1, 0}, true);
  book.Start(false, &t, &sunk);  // runs with its sink
  EXPECT_FALSE(bare.watched->load());
  book.Watch({{1, 0, 1}, {1, 1, 1}, {1, 2, 1}});
  EXPECT_TRUE(bare.watched->load());
  EXPECT_TRUE(bare.control->stop) << "a bare run is stopped to run again with its sink";
  EXPECT_TRUE(sunk.watched->load());
  EXPECT_FALSE(sunk.control->stop) << "a run with its sink streams from its next step";
  EXPECT_FALSE(book.cancelled({1, 0})) << "a stop for a watch is not a cancel";
  // A queued trial the latest heartbeat watched starts watched, as does one
  // claimed with send_telemetry; the next heartbeat's list replaces this one.
  RunningTrial next;
  book.Start(false, &t, &next);
  EXPECT_EQ(t.index, 2);
  EXPECT_TRUE(next.watched->load());
  book.Watch({});
  book.Start(/*stop=*/true, &t, &next);
  EXPECT_TRUE(next.watched->load());
  EXPECT_TRUE(next.control->stop);
}

TEST(LeaseBookTest, AFaultTakesTheTrialAndEveryQueuedOneToGiveBackWithTheError) {
  LeaseBook book;
  book.Add({Trial(0), Trial(1), Trial(2)});
  QueuedTrial t;
  RunningTrial r;
  book.Start(false, &t, &r);
  book.Finish({1, 0});
  book.Fault({1, 0}, 1, "map office: no copy");
  EXPECT_TRUE(book.has_faulty());
  EXPECT_EQ(book.queued(), 0u);
  EXPECT_EQ(HeldOf(book).size(), 3u) << "trials to give back are held until they are";
  std::string error;
  const std::vector<Lease> faulty = book.TakeFaulty(&error);
  EXPECT_EQ(error, "map office: no copy");
  ASSERT_EQ(faulty.size(), 3u);
  EXPECT_EQ(faulty[0].index, 0);
  EXPECT_FALSE(book.has_faulty());
  EXPECT_TRUE(book.Held().empty());
}

TEST(LeaseBookTest, StopAllStopsEveryRunningTrialAndProgressSaysHowFarEachGot) {
  LeaseBook book;
  book.Add({Trial(4), Trial(2)});
  QueuedTrial t;
  RunningTrial a, b;
  book.Start(false, &t, &a);
  book.Start(false, &t, &b);
  a.control->steps_done = 7;
  const std::vector<TrialProgress> p = book.Progress();
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].index, 2);  // in (sweep, index) order
  EXPECT_EQ(p[1].index, 4);
  EXPECT_EQ(p[1].steps_done, 7);
  book.StopAll();
  EXPECT_TRUE(a.control->stop);
  EXPECT_TRUE(b.control->stop);
  book.Requeue(Trial(9));
  EXPECT_EQ(book.TakeQueued().size(), 1u);
  EXPECT_EQ(book.RunningLeases().size(), 2u);
}

}  // namespace
}  // namespace vigil::worker
