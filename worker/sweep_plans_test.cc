// SweepPlans alone: claims as vigild would answer them (messages as plain
// data), decoded without a server or a map file.
#include "worker/sweep_plans.h"

#include <gtest/gtest.h>

namespace vigil::worker {
namespace {

// Four trials: k in {1, 2}, two repeats each.
constexpr const char* kSpec = R"({"name": "t", "base_seed": 5, "repeats": 2,
  "maps": [{"map": "office", "n": [6], "sources": ["open"]}],
  "grid": {"k": [1, 2]}, "fixed": {"steps": 600, "onset_min": 100, "onset_max": 200}})";

v1::SweepPlanSource Source(std::int64_t total = 4) {
  v1::SweepPlanSource s;
  s.set_spec_json(kSpec);
  s.set_total(total);
  (*s.mutable_map_sources())["office"].add_names("open");
  return s;
}

std::uint64_t SeedOf(std::int64_t index) {
  auto plan = PlanSweep(3, Source());
  EXPECT_TRUE(plan.ok()) << plan.status().message();
  return plan.ok() ? plan.value()->Trial(static_cast<std::uint64_t>(index)).params.seed : 0;
}

v1::TrialRange* AddRange(v1::ClaimTrialsResponse& resp, std::int64_t sweep, std::int64_t first, int count,
                         std::uint64_t first_seed) {
  v1::TrialRange* r = resp.add_ranges();
  r->set_sweep_id(sweep);
  r->set_first(first);
  r->set_count(count);
  r->set_attempt(2);
  r->set_first_seed(first_seed);
  return r;
}

TEST(SweepPlansTest, DecodesRangesByTheirPlanAndKeepsThePlanForTheNextClaims) {
  SweepPlans plans;
  EXPECT_TRUE(plans.planned().empty());
  v1::ClaimTrialsResponse first;
  (*first.mutable_plans())[3] = Source();
  AddRange(first, 3, 1, 2, SeedOf(1))->set_send_telemetry(true);
  const SweepPlans::Decoded a = plans.Decode(first, SweepPlans::Parse(first));
  EXPECT_TRUE(a.unplannable.empty()) << a.why;
  ASSERT_EQ(a.trials.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a.trials[i].sweep_id, 3);
    EXPECT_EQ(a.trials[i].index, static_cast<std::int64_t>(i + 1));
    EXPECT_EQ(a.trials[i].attempt, 2);
    EXPECT_TRUE(a.trials[i].send_telemetry);
    ASSERT_NE(a.trials[i].plan, nullptr);
  }
  EXPECT_EQ(a.trials[1].plan->Trial(2).params.k, 2);
  EXPECT_EQ(plans.planned(), (std::vector<std::int64_t>{3}));
  // The next claim carries no plan of the sweep: the one kept decodes it.
  v1::ClaimTrialsResponse next;
  AddRange(next, 3, 0, 1, SeedOf(0));
  const SweepPlans::Decoded b = plans.Decode(next, SweepPlans::Parse(next));
  ASSERT_EQ(b.trials.size(), 1u) << b.why;
  EXPECT_FALSE(b.trials[0].send_telemetry);
}

TEST(SweepPlansTest, ARangeThePlanDisagreesWithIsToBeGivenBackWithTheReason) {
  const auto why = [](v1::ClaimTrialsResponse resp) {
    SweepPlans plans;
    const SweepPlans::Decoded d = plans.Decode(resp, SweepPlans::Parse(resp));
    EXPECT_TRUE(d.trials.empty());
    EXPECT_NE(d.why.find("disagrees with vigild's (a vigil of another version)"), std::string::npos) << d.why;
    return d;
  };
  v1::ClaimTrialsResponse seed;
  (*seed.mutable_plans())[3] = Source();
  AddRange(seed, 3, 0, 3, SeedOf(0) + 1);
  const SweepPlans::Decoded d = why(seed);
  ASSERT_EQ(d.unplannable.size(), 3u);
  EXPECT_EQ(d.unplannable[2].sweep_id, 3);
  EXPECT_EQ(d.unplannable[2].index, 2);
  EXPECT_EQ(d.unplannable[2].attempt, 2);
  EXPECT_NE(d.why.find("sweep 3: trial 0 has another seed"), std::string::npos) << d.why;

  v1::ClaimTrialsResponse beyond;
  (*beyond.mutable_plans())[3] = Source();
  AddRange(beyond, 3, 3, 2, SeedOf(3));
  EXPECT_NE(why(beyond).why.find("not all in its plan of 4"), std::string::npos);

  v1::ClaimTrialsResponse no_plan;
  AddRange(no_plan, 9, 0, 1, 0);
  EXPECT_NE(why(no_plan).why.find("sweep 9: vigild sent no plan"), std::string::npos);

  v1::ClaimTrialsResponse other_total;
  (*other_total.mutable_plans())[3] = Source(/*total=*/5);
  AddRange(other_total, 3, 0, 1, SeedOf(0));
  EXPECT_NE(why(other_total).why.find("planned here as 4 trials, by vigild as 5"), std::string::npos);
}

TEST(SweepPlansTest, KeepsTheSixteenLatestSweeps) {
  SweepPlans plans;
  v1::ClaimTrialsResponse resp;
  for (std::int64_t sweep = 1; sweep <= 20; ++sweep) (*resp.mutable_plans())[sweep] = Source();
  plans.Decode(resp, SweepPlans::Parse(resp));
  std::vector<std::int64_t> want;
  for (std::int64_t sweep = 5; sweep <= 20; ++sweep) want.push_back(sweep);
  EXPECT_EQ(plans.planned(), want);
}

}  // namespace
}  // namespace vigil::worker
