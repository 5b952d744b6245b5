// ResultOutbox alone: when it is due and what one report takes.
#include "worker/result_outbox.h"

#include <gtest/gtest.h>

namespace vigil::worker {
namespace {

using namespace std::chrono_literals;
using Clock = ResultOutbox::Clock;

v1::TrialResult Result(std::int64_t index) {
  v1::TrialResult r;
  r.set_sweep_id(1);
  r.set_index(index);
  return r;
}

v1::TrialFailure Failure(std::int64_t index) {
  v1::TrialFailure f;
  f.set_sweep_id(1);
  f.set_index(index);
  f.set_error("bad");
  return f;
}

TEST(ResultOutboxTest, WakesTheReporterForTheFirstEntryAndWhenFull) {
  ResultOutbox box(/*report_every=*/3, /*interval=*/200ms);
  const auto t0 = Clock::now();
  EXPECT_TRUE(box.Add(Result(0), t0));    // it waited with no timeout
  EXPECT_FALSE(box.Add(Failure(1), t0));  // it waits for the interval already
  EXPECT_TRUE(box.Add(Result(2), t0));    // full
  EXPECT_EQ(box.size(), 3u);
}

TEST(ResultOutboxTest, IsDueWhenFullWhenTheOldestWaitedTheIntervalOrWhenFlushing) {
  ResultOutbox box(/*report_every=*/3, /*interval=*/200ms);
  const auto t0 = Clock::now();
  EXPECT_FALSE(box.Due(t0, /*flushing=*/true)) << "an empty outbox is never due";
  box.Add(Result(0), t0);
  box.Add(Result(1), t0 + 150ms);
  EXPECT_EQ(box.due_at(), t0 + 200ms);  // from the oldest entry
  EXPECT_FALSE(box.Due(t0 + 199ms, false));
  EXPECT_TRUE(box.Due(t0 + 200ms, false));
  EXPECT_TRUE(box.Due(t0 + 1ms, /*flushing=*/true));
  box.Add(Result(2), t0 + 160ms);
  EXPECT_TRUE(box.Due(t0 + 1ms, false));
}

TEST(ResultOutboxTest, TakesAtMostReportEveryResultsFirstAndNamesTheirTrials) {
  ResultOutbox box(/*report_every=*/4, /*interval=*/200ms);
  const auto t0 = Clock::now();
  for (int i = 0; i < 3; ++i) box.Add(Result(i), t0);
  for (int i = 3; i < 6; ++i) box.Add(Failure(i), t0);
  v1::ReportResultsRequest first;
  EXPECT_EQ(box.Take(&first), (std::vector<TrialKey>{{1, 0}, {1, 1}, {1, 2}, {1, 3}}));
  EXPECT_EQ(first.results_size(), 3);
  ASSERT_EQ(first.failures_size(), 1);
  EXPECT_EQ(first.failures(0).error(), "bad");
  EXPECT_EQ(box.size(), 2u);
  v1::ReportResultsRequest second;
  EXPECT_EQ(box.Take(&second), (std::vector<TrialKey>{{1, 4}, {1, 5}}));
  EXPECT_EQ(box.size(), 0u);
  // The next entry starts a new interval.
  box.Add(Result(6), t0 + 1s);
  EXPECT_EQ(box.due_at(), t0 + 1s + 200ms);
}

}  // namespace
}  // namespace vigil::worker
