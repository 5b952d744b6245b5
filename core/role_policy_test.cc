// The role policies: each rule on hand-made views, and through RunTrial on
// Cumberland: a degenerate case of every policy (a give-up time beyond the
// trial, thresholds no reading reaches) runs exactly as static, outcome and
// telemetry bit for bit, though the trial then takes its adaptive path; the
// live cases change roles, and only as the rules say.
#include "core/role_policy.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/patrol_test_world.h"
#include "core/role_threshold.h"
#include "core/trial.h"

namespace vigil {
namespace {

// A trial's telemetry as bytes, field by field, for exact comparison; and
// each robot's role per step.
class Recorder : public TelemetrySink {
 public:
  void OnStep(const StepFrame& f) override {
    auto put = [this](const auto& v) { bytes.append(reinterpret_cast<const char*>(&v), sizeof v); };
    put(f.step);
    put(f.signal_on);
    put(f.found);
    roles.emplace_back();
    modes.emplace_back();
    for (const RobotFrame& r : f.robots) {
      put(r.id);
      put(static_cast<int>(r.role));
      put(static_cast<int>(r.mode));
      put(r.position.x);
      put(r.position.y);
      put(r.has_goal);
      put(r.goal.x);
      put(r.goal.y);
      put(r.rssi);
      put(r.has_estimate);
      put(r.best_position.x);
      put(r.best_position.y);
      put(r.best_rssi);
      put(r.knows_found);
      roles.back().push_back(r.role);
      modes.back().push_back(r.mode);
    }
    for (double v : f.node_idleness) put(v);
  }
  std::string bytes;
  std::vector<std::vector<Role>> roles;  // [step - 1][robot]
  std::vector<std::vector<Mode>> modes;
};

struct TrialRun {
  TrialResult result;
  Recorder telemetry;
};

TrialRun RunOn(const TrialParams& p, bool with_telemetry = true) {
  auto world = PatrolTestCumberland();
  TrialRun run;
  if (!world) return run;
  auto r = RunTrial(*world, p, with_telemetry ? &run.telemetry : nullptr);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (r.ok()) run.result = r.value();
  return run;
}

void ExpectSameOutcome(const TrialResult& a, const TrialResult& b) {
  EXPECT_EQ(a.idleness, b.idleness);
  EXPECT_EQ(a.max_idleness, b.max_idleness);
  EXPECT_EQ(a.node_idleness, b.node_idleness);
  EXPECT_EQ(a.onset, b.onset);
  EXPECT_EQ(a.found, b.found);
  EXPECT_EQ(a.found_step, b.found_step);
  EXPECT_EQ(a.ttf, b.ttf);
  EXPECT_EQ(a.found_by, b.found_by);
  EXPECT_EQ(a.search_steps, b.search_steps);
  EXPECT_EQ(a.searchers, b.searchers);
  EXPECT_EQ(a.visit_idleness, b.visit_idleness);
  EXPECT_EQ(a.visit_idleness_worst, b.visit_idleness_worst);
  EXPECT_EQ(a.visit_idleness_max, b.visit_idleness_max);
  EXPECT_EQ(a.role_switches, b.role_switches);
  EXPECT_EQ(a.robot_role_switches, b.robot_role_switches);
  EXPECT_EQ(a.robot_search_steps, b.robot_search_steps);
}

// The paper's hard cases and easy ones: PM on and off, a short range and
// global, both searchers' kinds of failure (All Search at 1.5 m).
std::vector<TrialParams> Cases() {
  std::vector<TrialParams> out;
  for (bool pm : {true, false}) {
    for (double range : {1.5, TrialParams::kGlobal}) {
      for (int k : {3, 6}) {
        TrialParams p;
        p.n = 6;
        p.k = k;
        p.pm = pm;
        p.comm_range = range;
        p.seed = 11 + static_cast<std::uint64_t>(k) + (pm ? 100 : 0);
        out.push_back(p);
      }
    }
  }
  out[1].algorithm = "ecoli";
  out[6].algorithm = "hcpso";
  return out;
}

// Each policy with parameters under which it never changes a role.
std::vector<TrialParams> Degenerate(TrialParams p) {
  std::vector<TrialParams> out;
  p.roles = "give-up";
  p.give_up_after = p.steps + 1;  // beyond the trial
  out.push_back(p);
  p.roles = "recruit";
  p.recruit_rssi = p.found_threshold;  // a robot that knows this knows it is found
  out.push_back(p);
  p.recruit_rssi = -200;
  p.recruit_cap = 0;  // hears fewer than none: never
  out.push_back(p);
  for (const char* name : {"threshold", "threshold-learn"}) {
    p.roles = name;
    p.stimulus_rssi_from = p.found_threshold;        // no unaware robot's estimate reaches it
    p.stimulus_idleness_from = p.steps;              // no belief reaches it
    p.role_period = 1;
    out.push_back(p);
  }
  return out;
}

TEST(RolePolicyTest, RegistryKnowsEveryPolicyInOrder) {
  EXPECT_EQ(RolePolicyNames(), "static, give-up, recruit, threshold, threshold-learn");
  for (const char* name : {"static", "give-up", "recruit", "threshold", "threshold-learn"}) {
    const RolePolicy* policy = FindRolePolicy(name);
    ASSERT_NE(policy, nullptr) << name;
    EXPECT_STREQ(policy->name(), name);
  }
  EXPECT_EQ(FindRolePolicy("Static"), nullptr);
  TrialParams p;
  EXPECT_EQ(FindRolePolicy("static")->Start(p), nullptr);  // no team: the fixed-role path
  p.roles = "adaptive";
  const Status s = p.Validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("roles: unknown 'adaptive' (known: static, give-up"), std::string::npos) << s.message();
}

TEST(RolePolicyTest, ParametersAreCheckedByName) {
  struct Bad {
    void (*set)(TrialParams&);
    const char* field;
  };
  for (const Bad& b : {Bad{[](TrialParams& p) { p.give_up_after = 0; }, "give_up_after"},
                       Bad{[](TrialParams& p) { p.recruit_cap = -1; }, "recruit_cap"},
                       Bad{[](TrialParams& p) { p.role_period = 0; }, "role_period"},
                       Bad{[](TrialParams& p) { p.threshold_signal = 0; }, "threshold_signal"},
                       Bad{[](TrialParams& p) { p.threshold_idleness = -1; }, "threshold_idleness"},
                       Bad{[](TrialParams& p) { p.recruit_rssi = std::numeric_limits<double>::infinity(); },
                           "recruit_rssi"},
                       Bad{[](TrialParams& p) { p.stimulus_idleness_from = -1; }, "stimulus_idleness_from"},
                       Bad{[](TrialParams& p) { p.threshold_learning = 1; }, "threshold_learning"}}) {
    TrialParams p;
    b.set(p);
    const Status s = p.Validate();
    ASSERT_FALSE(s.ok()) << b.field;
    EXPECT_EQ(s.message().rfind(std::string(b.field) + ":", 0), 0u) << s.message();
  }
}

TEST(RolePolicyTest, RoleConfigNamesEachPolicysOwnParameters) {
  TrialParams p;
  EXPECT_EQ(RoleConfigOf(p), "");
  p.roles = "give-up";
  p.give_up_after = 150;
  EXPECT_EQ(RoleConfigOf(p), "give_up_after=150");
  p.roles = "recruit";
  EXPECT_EQ(RoleConfigOf(p), "recruit_rssi=-50;recruit_cap=4");
  p.roles = "threshold-learn";
  EXPECT_EQ(RoleConfigOf(p),
            "threshold_signal=30;threshold_idleness=300;stimulus_rssi_from=-90;stimulus_idleness_from=0;"
            "role_period=10;threshold_learning=0.1");
}

TEST(RolePolicyTest, ResponseThresholdIsHalfAtTheta) {
  EXPECT_EQ(ResponseThreshold(0, 10), 0);
  EXPECT_EQ(ResponseThreshold(-5, 10), 0);
  EXPECT_DOUBLE_EQ(ResponseThreshold(10, 10), 0.5);
  EXPECT_DOUBLE_EQ(ResponseThreshold(20, 10), 0.8);
  EXPECT_LT(ResponseThreshold(1, 10), 0.01);
}

// RoleSenses with fixed answers.
struct FixedSenses : RoleSenses {
  double idleness = 0;
  int searchers = 0;
  double BelievedIdleness(int) const override { return idleness; }
  int SearchersHeard(int) const override { return searchers; }
};

RoleView ViewOf(const TrialParams& p, const FixedSenses& senses, Role role, Mode mode, double rssi, int t) {
  RoleView v;
  v.id = 0;
  v.t = t;
  v.role = role;
  v.mode = mode;
  v.known_best = {{1, 1}, rssi};
  v.senses = &senses;
  v.params = &p;
  return v;
}

TEST(RolePolicyTest, GiveUpAfterExactlyTStepsWithoutABetterEstimateAndBackOnABetterOne) {
  TrialParams p;
  p.roles = "give-up";
  p.give_up_after = 100;
  auto team = FindRolePolicy("give-up")->Start(p);
  ASSERT_NE(team, nullptr);
  Rng rng(1);
  FixedSenses senses;
  // A patroller of the initial split never searches, whatever it knows.
  EXPECT_EQ(team->Decide(ViewOf(p, senses, Role::kPatroller, Mode::kPatrol, -21, 50), rng), RoleChange::kKeep);
  RoleView v = ViewOf(p, senses, Role::kSearcher, Mode::kSearch, -60, 0);
  v.id = 1;
  v.search_since = 500;
  v.improved_at = 520;  // later than the start: the clock runs from here
  v.t = 619;
  EXPECT_EQ(team->Decide(v, rng), RoleChange::kKeep);
  v.t = 620;
  EXPECT_EQ(team->Decide(v, rng), RoleChange::kToPatrol);
  // Back on patrol it searches again only on a strictly better estimate.
  v.role = Role::kPatroller;
  v.mode = Mode::kPatrol;
  v.t = 700;
  EXPECT_EQ(team->Decide(v, rng), RoleChange::kKeep);
  v.known_best.rssi = -59.5;
  EXPECT_EQ(team->Decide(v, rng), RoleChange::kToSearch);
}

TEST(RolePolicyTest, RecruitAtTheThresholdWhileUnderTheCap) {
  TrialParams p;
  p.roles = "recruit";
  p.recruit_rssi = -55;
  p.recruit_cap = 2;
  auto team = FindRolePolicy("recruit")->Start(p);
  Rng rng(1);
  FixedSenses senses;
  EXPECT_EQ(team->Decide(ViewOf(p, senses, Role::kPatroller, Mode::kPatrol, -55.01, 9), rng), RoleChange::kKeep);
  EXPECT_EQ(team->Decide(ViewOf(p, senses, Role::kPatroller, Mode::kPatrol, -55, 9), rng), RoleChange::kToSearch);
  senses.searchers = 1;
  EXPECT_EQ(team->Decide(ViewOf(p, senses, Role::kPatroller, Mode::kPatrol, -40, 9), rng), RoleChange::kToSearch);
  senses.searchers = 2;
  EXPECT_EQ(team->Decide(ViewOf(p, senses, Role::kPatroller, Mode::kPatrol, -40, 9), rng), RoleChange::kKeep);
  // Searchers never give up.
  senses.searchers = 0;
  EXPECT_EQ(team->Decide(ViewOf(p, senses, Role::kSearcher, Mode::kSearch, -89, 1999), rng), RoleChange::kKeep);
}

// The fraction of fresh teams that take `change` at their first decision.
double SwitchRate(const TrialParams& p, const FixedSenses& senses, Role role, Mode mode, double rssi,
                  RoleChange change, int trials) {
  Rng rng(7);
  int hits = 0;
  for (int i = 0; i < trials; ++i) {
    auto team = StartThresholdTeam(p, false);
    hits += team->Decide(ViewOf(p, senses, role, mode, rssi, p.role_period), rng) == change;
  }
  return static_cast<double>(hits) / trials;
}

TEST(RolePolicyTest, ThresholdSwitchesWithTheModelsProbability) {
  TrialParams p;
  p.roles = "threshold";
  p.threshold_signal = 20;
  p.threshold_idleness = 100;
  p.stimulus_rssi_from = -90;
  p.stimulus_idleness_from = 50;
  FixedSenses senses;
  senses.idleness = 150;  // patrol stimulus 100 = theta: T = 1/2
  // Search stimulus 20 = theta: T = 1/2. A patroller leaves with
  // 1/2 * (1 - 1/2) = 1/4; 20,000 draws put the rate within 0.015 of it
  // (five standard deviations).
  const int trials = 20000;
  EXPECT_NEAR(SwitchRate(p, senses, Role::kPatroller, Mode::kPatrol, -70, RoleChange::kToSearch, trials), 0.25, 0.015);
  // A stronger estimate (stimulus 40: T = 0.8) holds a searcher: 1/2 * 0.2.
  EXPECT_NEAR(SwitchRate(p, senses, Role::kSearcher, Mode::kSearch, -50, RoleChange::kToPatrol, trials), 0.1, 0.011);
  // Below both floors: never, and no draw.
  senses.idleness = 40;
  EXPECT_EQ(SwitchRate(p, senses, Role::kSearcher, Mode::kSearch, -95, RoleChange::kToPatrol, 1000), 0);
  EXPECT_EQ(SwitchRate(p, senses, Role::kPatroller, Mode::kPatrol, -95, RoleChange::kToSearch, 1000), 0);
  // Only every role_period steps.
  auto team = StartThresholdTeam(p, false);
  Rng rng(3);
  senses.idleness = 0;
  int switched = 0;
  for (int t = 1; t < p.role_period; ++t) {
    switched += team->Decide(ViewOf(p, senses, Role::kPatroller, Mode::kPatrol, -21, t), rng) != RoleChange::kKeep;
  }
  EXPECT_EQ(switched, 0);
}

TEST(RolePolicyTest, LearnedThresholdsMakeSearchersStay) {
  TrialParams p;
  p.roles = "threshold-learn";
  p.threshold_learning = 0.2;
  FixedSenses senses;
  senses.idleness = p.threshold_idleness;  // patrol pull 1/2
  const double rssi = p.stimulus_rssi_from + p.threshold_signal;  // search pull 1/2 at first
  // Searchers that keep searching (decisions they survive) leave less and
  // less often: their search threshold falls, their patrol one rises.
  const int teams = 4000;
  int first = 0, later = 0;
  Rng rng(5);
  for (int i = 0; i < teams; ++i) {
    auto team = StartThresholdTeam(p, true);
    RoleView v = ViewOf(p, senses, Role::kSearcher, Mode::kSearch, rssi, p.role_period);
    first += team->Decide(v, rng) == RoleChange::kToPatrol;
    for (int d = 2; d <= 12; ++d) {
      v.t = d * p.role_period;
      if (team->Decide(v, rng) == RoleChange::kToPatrol) {
        if (d == 12) ++later;
        break;
      }
    }
  }
  EXPECT_NEAR(static_cast<double>(first) / teams, 0.25, 0.04);
  // By the 12th decision the thresholds have moved by 0.8^11 and 1.2^11 to
  // their bounds: patrol pull 100^2 / (100^2 + 3000^2) ~ 0.001.
  EXPECT_LT(later, teams / 100);
  // Without learning the same searchers keep leaving at 1/4.
  Rng rng2(5);
  int fixed_later = 0;
  for (int i = 0; i < teams; ++i) {
    auto team = StartThresholdTeam(p, false);
    RoleView v = ViewOf(p, senses, Role::kSearcher, Mode::kSearch, rssi, 12 * p.role_period);
    fixed_later += team->Decide(v, rng2) == RoleChange::kToPatrol;
  }
  EXPECT_NEAR(static_cast<double>(fixed_later) / teams, 0.25, 0.04);
}

TEST(RolePolicyTest, EachDegenerateCaseRunsExactlyAsStatic) {
  for (const TrialParams& base : Cases()) {
    const TrialRun ref = RunOn(base);
    ASSERT_FALSE(ref.telemetry.bytes.empty());
    EXPECT_EQ(ref.result.role_switches, 0);
    for (const TrialParams& p : Degenerate(base)) {
      SCOPED_TRACE(p.roles + " " + RoleConfigOf(p) + " pm=" + (p.pm ? "true" : "false") + " k=" +
                   std::to_string(p.k) + " range=" + std::to_string(p.comm_range));
      ASSERT_NE(FindRolePolicy(p.roles)->Start(p), nullptr);  // the adaptive path, not the fixed one
      const TrialRun run = RunOn(p);
      ExpectSameOutcome(run.result, ref.result);
      EXPECT_TRUE(run.telemetry.bytes == ref.telemetry.bytes);
      // And without telemetry, where the trial skips the most.
      ExpectSameOutcome(RunOn(p, false).result, RunOn(base, false).result);
    }
  }
}

TEST(RolePolicyTest, StaticIgnoresThePoliciesParameters) {
  TrialParams p = Cases()[2];
  const TrialRun ref = RunOn(p);
  p.give_up_after = 1;
  p.recruit_rssi = -200;
  p.threshold_signal = 1;
  p.stimulus_idleness_from = 0;
  ExpectSameOutcome(RunOn(p).result, ref.result);
}

// All Search without PM at 1.5 m: the searchers stall at their own best
// readings, and give-up sends them back to patrol.
TEST(RolePolicyTest, GiveUpSendsStalledSearchersBackToPatrol) {
  TrialParams p;
  p.n = 6;
  p.k = 6;
  p.pm = false;
  p.comm_range = 1.5;
  p.seed = 3;
  p.roles = "give-up";
  p.give_up_after = 60;
  const TrialRun run = RunOn(p);
  ASSERT_GT(run.result.role_switches, 0);
  int total = 0, search = 0;
  for (int id = 0; id < p.n; ++id) {
    total += run.result.robot_role_switches[id];
    search += run.result.robot_search_steps[id];
  }
  EXPECT_EQ(total, run.result.role_switches);
  EXPECT_EQ(search, run.result.search_steps);
  // The telemetry shows each switch: a searching searcher becomes a
  // returning patroller, and a patroller that searches again had a better
  // estimate than it held.
  int seen = 0;
  const auto& roles = run.telemetry.roles;
  const auto& modes = run.telemetry.modes;
  for (std::size_t s = 1; s < roles.size(); ++s) {
    for (int id = 0; id < p.n; ++id) {
      if (roles[s][id] == roles[s - 1][id]) continue;
      ++seen;
      if (roles[s][id] == Role::kPatroller) {
        EXPECT_EQ(modes[s - 1][id], Mode::kSearch) << "step " << s + 1;
        EXPECT_EQ(modes[s][id], Mode::kReturn) << "step " << s + 1;
      } else {
        EXPECT_EQ(modes[s - 1][id], Mode::kPatrol) << "step " << s + 1;
        EXPECT_EQ(modes[s][id], Mode::kSearch) << "step " << s + 1;
      }
    }
  }
  EXPECT_EQ(seen, run.result.role_switches);
  // Static keeps all six searching at their stalls for the rest of the
  // trial: give-up spends fewer robot-steps searching.
  p.roles = "static";
  EXPECT_LT(run.result.search_steps, RunOn(p).result.search_steps);
}

// With PM and no searchers at all, recruitment makes patrollers that sense
// the signal into searchers; static never searches.
TEST(RolePolicyTest, RecruitTurnsPatrollersWhoSenseTheSignalIntoSearchers) {
  TrialParams p;
  p.n = 6;
  p.k = 0;
  p.pm = true;
  p.comm_range = TrialParams::kGlobal;
  p.seed = 5;
  p.roles = "recruit";
  p.recruit_rssi = -70;
  p.recruit_cap = 2;
  const TrialRun run = RunOn(p);
  EXPECT_GT(run.result.role_switches, 0);
  EXPECT_LE(run.result.role_switches, p.n);  // recruits never go back
  EXPECT_GT(run.result.search_steps, 0);
  // The cap: at global range a patroller hears every searching robot, so
  // none joins on a step that starts with recruit_cap of them searching.
  const auto& roles = run.telemetry.roles;
  const auto& modes = run.telemetry.modes;
  int joined_under_cap = 0;
  for (std::size_t s = 1; s < roles.size(); ++s) {
    int searching = 0;
    for (Mode m : modes[s - 1]) searching += m == Mode::kSearch;
    for (int id = 0; id < p.n; ++id) {
      if (roles[s][id] == Role::kSearcher && roles[s - 1][id] == Role::kPatroller) {
        EXPECT_LT(searching, p.recruit_cap) << "step " << s + 1;
        ++joined_under_cap;
      }
    }
  }
  EXPECT_EQ(joined_under_cap, run.result.role_switches);
  p.roles = "static";
  EXPECT_EQ(RunOn(p).result.search_steps, 0);
}

TEST(RolePolicyTest, AdaptiveTrialsAreBitIdenticalRunToRun) {
  for (const char* name : {"give-up", "recruit", "threshold", "threshold-learn"}) {
   for (int c : {0, 2, 3, 4}) {
    TrialParams p = Cases()[c];
    p.roles = name;
    p.give_up_after = 80;
    p.recruit_rssi = -75;
    const TrialRun a = RunOn(p), b = RunOn(p);
    ExpectSameOutcome(a.result, b.result);
    EXPECT_TRUE(a.telemetry.bytes == b.telemetry.bytes) << name;
    // Telemetry does not change the outcome.
    ExpectSameOutcome(RunOn(p, false).result, a.result);
   }
  }
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// Without telemetry the trial skips readings nothing reads; under a role
// policy a patroller's readings count (it may become a searcher, whose own
// best the search reads). Many seeds, so patrollers that hear a better
// estimate than they sensed, then pass weaker signal, then switch, occur.
// Without telemetry a patroller skips sensing where it cannot sense more
// than its own best; the search a recruit starts reads the reading of the
// step it joins (E. coli compares it with the next), which must then be
// taken all the same.
TEST(RolePolicyTest, WorkSkippedWithoutTelemetryDoesNotChangeAdaptiveOutcomes) {
  for (const char* name : {"give-up", "recruit", "threshold", "threshold-learn"}) {
    for (std::uint64_t seed = 1; seed <= 36; ++seed) {
      TrialParams p;
      p.n = 12;
      p.k = 2;
      p.comm_range = 4;
      p.seed = seed;
      p.algorithm = seed % 3 == 0 ? "pso" : seed % 3 == 1 ? "ecoli" : "hcpso";
      p.roles = name;
      p.give_up_after = 100;
      p.recruit_rssi = -75;
      p.threshold_signal = 15;
      SCOPED_TRACE(std::string(name) + " " + p.algorithm + " seed " + std::to_string(seed));
      ExpectSameOutcome(RunOn(p, false).result, RunOn(p).result);
    }
  }
}

}  // namespace
}  // namespace vigil
