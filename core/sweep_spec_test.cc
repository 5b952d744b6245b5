#include "core/sweep_spec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/analysis.h"
#include "core/params_json.h"
#include "core/patrol_strategy.h"
#include "core/trial_params.h"

namespace vigil {
namespace {

// True when `s` contains `part`; the failure shows the whole message.
::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

// The map catalog as validation sees it, without any files.
const MapSourcesLookup kLookup = [](const std::string& map) -> std::optional<std::vector<std::string>> {
  if (map == "cumberland" || map == "office") return std::vector<std::string>{"open", "corner", "obstructed"};
  // patrolling_sim's other maps, as maps/ names their one source.
  for (const char* m : {"1r5", "DIAG_labs", "example", "grid", "broughton"}) {
    if (map == m) return std::vector<std::string>{"centre"};
  }
  return std::nullopt;
};

std::string Render(const std::vector<SpecError>& errors) {
  std::string s;
  for (const SpecError& e : errors) s += "  [" + e.path + "] " + e.message + "\n";
  return s;
}

// An error at exactly `path` whose message contains `part`.
::testing::AssertionResult HasError(const std::vector<SpecError>& errors, const std::string& path,
                                    const std::string& part) {
  for (const SpecError& e : errors) {
    if (e.path == path && e.message.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "no error at '" << path << "' containing \"" << part << "\"; errors:\n"
                                       << Render(errors);
}

// Any error whose path starts with `prefix`.
::testing::AssertionResult HasErrorUnder(const std::vector<SpecError>& errors, const std::string& prefix) {
  for (const SpecError& e : errors) {
    if (e.path.rfind(prefix, 0) == 0) return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure() << "no error under '" << prefix << "'; errors:\n" << Render(errors);
}

std::vector<SpecError> Errors(const std::string& json, const SweepLimits& limits = {}) {
  SweepSpec spec;
  return ValidateSweepSpec(json, kLookup, &spec, limits);
}

// A small valid spec; the parts can be replaced one at a time.
struct SpecText {
  std::string top = R"("name": "t", "base_seed": 7, "repeats": 2)";
  std::string maps = R"([{"map": "cumberland", "n": [6], "sources": ["open"]}])";
  std::string grid = R"({"k": [0, 3], "algorithm": ["pso", "ecoli"], "comm_range": [2.5, "global"]})";
  std::string extra;  // more top-level members, with a leading comma

  std::string str() const {
    return "{" + top + ", \"maps\": " + maps + ", \"grid\": " + grid + extra + "}";
  }
};

SweepSpec Parse(const std::string& json) {
  Result<SweepSpec> r = ParseSweepSpec(json, kLookup);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? r.value() : SweepSpec{};
}

SweepPlan Preset(const std::string& name) {
  const std::optional<std::string> json = PresetSpecJson(name);
  EXPECT_TRUE(json.has_value()) << name;
  return SweepPlan(Parse(json.value_or("{}")));
}

// Every parameter but the seed, as text, plus the repeat: a trial's identity.
std::string Identity(const SweepTrial& t) {
  std::string s;
  for (const ParamInfo& info : TrialParamInfo()) {
    if (std::string(info.name) == "seed") continue;
    s += std::string(info.name) + "=" + FormatTrialParam(t.params, info.name) + ";";
  }
  return s + "repeat=" + std::to_string(t.repeat);
}

const SweepAxis* Axis(const SweepSpec& spec, const std::string& name) {
  for (const SweepAxis& a : spec.axes) {
    if (a.param == name) return &a;
  }
  return nullptr;
}

// --- presets ------------------------------------------------------------

TEST(SweepSpecTest, PresetNamesListPaperAndDemo) {
  const std::vector<std::string> names = PresetNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "paper"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "demo"), names.end());
  EXPECT_FALSE(PresetSpecJson("no-such-preset").has_value());
}

// Each preset is a file presets/NAME.json compiled in: its spec's name is
// the file's, and it is a valid spec of at least one trial.
TEST(SweepSpecTest, EveryPresetIsNamedForItsFileAndValid) {
  for (const std::string& name : PresetNames()) {
    const SweepPlan plan = Preset(name);
    EXPECT_EQ(plan.spec().name, name);
    EXPECT_GT(plan.size(), 0u) << name;
  }
}

TEST(SweepSpecTest, PaperPresetExpandsToTable1) {
  // Per (map, N): (N + 1) values of k x 3 algorithms x 6 comm ranges x 2 PM
  // x 3 sources x 15 repeats = (N + 1) x 1620:
  //   cumberland  6:  7 x 1620 = 11,340
  //   cumberland 12: 13 x 1620 = 21,060
  //   office     12: 13 x 1620 = 21,060
  //   office     20: 21 x 1620 = 34,020
  // in all 87,480 (SPEC section 3).
  const SweepPlan plan = Preset("paper");
  EXPECT_EQ(plan.size(), 87480u);
  ASSERT_EQ(plan.blocks().size(), 4u);
  const struct {
    const char* map;
    int n;
    std::uint64_t first, count;
  } want[] = {{"cumberland", 6, 0, 11340},
              {"cumberland", 12, 11340, 21060},
              {"office", 12, 32400, 21060},
              {"office", 20, 53460, 34020}};
  for (int b = 0; b < 4; ++b) {
    SCOPED_TRACE(b);
    EXPECT_EQ(plan.blocks()[b].map, want[b].map);
    EXPECT_EQ(plan.blocks()[b].n, want[b].n);
    EXPECT_EQ(plan.blocks()[b].first, want[b].first);
    EXPECT_EQ(plan.blocks()[b].count, want[b].count);
  }
  EXPECT_EQ(plan.spec().repeats, 15);
  EXPECT_TRUE(plan.spec().k_all);
  EXPECT_EQ(plan.Trial(0).params.steps, 2000);
}

TEST(SweepSpecTest, PaperPresetDecodesIndicesByMixedRadix) {
  const SweepPlan plan = Preset("paper");
  // The last trial: office N = 20, the last source, k = N, the last value of
  // every axis (algorithm ecoli, comm range global, pm false), repeat 14.
  const SweepTrial last = plan.Trial(87479);
  EXPECT_EQ(last.params.map, "office");
  EXPECT_EQ(last.params.n, 20);
  EXPECT_EQ(last.params.source, "obstructed");
  EXPECT_EQ(last.params.k, 20);
  EXPECT_EQ(last.params.algorithm, "ecoli");
  EXPECT_TRUE(last.params.global_comm());
  EXPECT_FALSE(last.params.pm);
  EXPECT_EQ(last.repeat, 14);

  // The first trial of the office N = 12 block.
  const SweepTrial first = plan.Trial(32400);
  EXPECT_EQ(first.params.map, "office");
  EXPECT_EQ(first.params.n, 12);
  EXPECT_EQ(first.params.source, "open");
  EXPECT_EQ(first.params.k, 0);
  EXPECT_EQ(first.params.algorithm, "pso");
  EXPECT_EQ(FormatTrialParam(first.params, "comm_range"), "1.5");
  EXPECT_TRUE(first.params.pm);
  EXPECT_EQ(first.repeat, 0);

  // Inside cumberland N = 6: source, k, then the axes in name order
  // (algorithm 3, comm_range 6, pm 2), then the repeat (15), fastest last.
  // source corner (1), k 4, algorithm hcpso (1), comm range 4 m (2),
  // pm false (1), repeat 7:
  const std::uint64_t i = ((((1 * 7 + 4) * 3 + 1) * 6 + 2) * 2 + 1) * 15 + 7;
  const SweepTrial t = plan.Trial(i);
  EXPECT_EQ(t.index, i);
  EXPECT_EQ(t.params.map, "cumberland");
  EXPECT_EQ(t.params.n, 6);
  EXPECT_EQ(t.params.source, "corner");
  EXPECT_EQ(t.params.k, 4);
  EXPECT_EQ(t.params.algorithm, "hcpso");
  EXPECT_EQ(t.params.comm_range, 4.0);
  EXPECT_FALSE(t.params.pm);
  EXPECT_EQ(t.repeat, 7);
}

TEST(SweepSpecTest, DemoPresetIsSmallAndCoversEveryFactor) {
  const SweepPlan plan = Preset("demo");
  EXPECT_LE(plan.size(), 300u);
  EXPECT_GT(plan.size(), 0u);
  std::set<std::string> algorithms;
  std::set<bool> pms;
  std::set<Distribution> distributions;
  for (std::uint64_t i = 0; i < plan.size(); ++i) {
    const SweepTrial t = plan.Trial(i);
    algorithms.insert(t.params.algorithm);
    pms.insert(t.params.pm);
    distributions.insert(DistributionOf(t.params.k, t.params.n));
    EXPECT_TRUE(t.params.Validate().ok()) << i << ": " << t.params.Validate().message();
  }
  EXPECT_EQ(algorithms, (std::set<std::string>{"pso", "hcpso", "ecoli"}));
  EXPECT_EQ(pms, (std::set<bool>{true, false}));
  EXPECT_EQ(distributions.size(), static_cast<std::size_t>(kDistributionCount));
}

// --- expansion -----------------------------------------------------------

TEST(SweepSpecTest, TrialIsDeterministic) {
  const SweepPlan plan = Preset("demo");
  const SweepPlan again = Preset("demo");
  for (std::uint64_t i : {0ull, 1ull, 57ull, 251ull}) {
    const SweepTrial a = plan.Trial(i), b = plan.Trial(i), c = again.Trial(i);
    EXPECT_EQ(Identity(a), Identity(b));
    EXPECT_EQ(a.params.seed, b.params.seed);
    EXPECT_EQ(Identity(a), Identity(c));
    EXPECT_EQ(a.params.seed, c.params.seed);
  }
}

// Trial() keeps the last configuration it decoded on each thread: in index
// order, in any order, with two plans interleaved and on several threads,
// every trial is the one its index says, seeded as TrialSeed says.
TEST(SweepSpecTest, TrialsDecodeTheSameInAnyOrderPlanAndThread) {
  const SweepPlan paper = Preset("paper");
  const SweepPlan demo = Preset("demo");
  auto same = [](const SweepTrial& a, const SweepTrial& b) {
    return a.index == b.index && a.repeat == b.repeat &&
           TrialParamsJson(a.params, a.repeat) == TrialParamsJson(b.params, b.repeat);
  };
  std::vector<SweepTrial> in_order;
  for (std::uint64_t i = 0; i < paper.size(); ++i) in_order.push_back(paper.Trial(i));
  for (std::uint64_t i = 0; i < paper.size(); i += 97) {
    const SweepTrial& t = in_order[i];
    ASSERT_EQ(t.params.seed, TrialSeed(paper.spec().base_seed, t.params, t.repeat)) << "trial " << i;
  }
  // Backwards, and a demo trial between every two: no trial may come from
  // the cache of another configuration or plan.
  for (std::uint64_t i = paper.size(); i-- > 0;) {
    const SweepTrial d = demo.Trial(i % demo.size());
    ASSERT_TRUE(same(paper.Trial(i), in_order[i])) << "trial " << i;
    ASSERT_EQ(d.params.seed, TrialSeed(demo.spec().base_seed, d.params, d.repeat));
  }
  std::vector<std::thread> threads;
  std::atomic<int> wrong{0};
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      for (std::uint64_t i = static_cast<std::uint64_t>(k); i < paper.size(); i += 7) {
        if (!same(paper.Trial(i), in_order[i])) ++wrong;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST(SweepSpecTest, EveryIndexIsADistinctTrialWithADistinctSeed) {
  const SweepPlan plan = Preset("demo");
  std::set<std::string> ids;
  std::set<std::uint64_t> seeds;
  for (std::uint64_t i = 0; i < plan.size(); ++i) {
    const SweepTrial t = plan.Trial(i);
    EXPECT_EQ(t.index, i);
    EXPECT_TRUE(ids.insert(Identity(t)).second) << "index " << i << " repeats " << Identity(t);
    seeds.insert(t.params.seed);
  }
  EXPECT_EQ(ids.size(), plan.size());
  EXPECT_EQ(seeds.size(), plan.size());  // 64-bit seeds: a collision here is a bug
}

TEST(SweepSpecTest, RepeatVariesFastestThenTheLastAxis) {
  // demo: repeats 3; axes in name order algorithm [pso, hcpso, ecoli],
  // comm_range [2.5, global], pm [true, false]; so 3 x 2 x 2 x 3 = 36
  // trials per k.
  const SweepPlan plan = Preset("demo");
  for (int r = 0; r < 3; ++r) {
    const SweepTrial t = plan.Trial(r);
    EXPECT_EQ(t.repeat, r);
    EXPECT_EQ(t.params.k, 0);
    EXPECT_EQ(t.params.algorithm, "pso");
    EXPECT_EQ(t.params.comm_range, 2.5);
    EXPECT_TRUE(t.params.pm);
  }
  EXPECT_EQ(plan.Trial(3).repeat, 0);
  EXPECT_FALSE(plan.Trial(3).params.pm);
  EXPECT_EQ(plan.Trial(3).params.comm_range, 2.5);
  EXPECT_TRUE(plan.Trial(6).params.pm);
  EXPECT_TRUE(plan.Trial(6).params.global_comm());
  EXPECT_EQ(plan.Trial(6).params.algorithm, "pso");
  EXPECT_EQ(plan.Trial(12).params.algorithm, "hcpso");
  EXPECT_EQ(plan.Trial(24).params.algorithm, "ecoli");
  EXPECT_EQ(plan.Trial(35).params.k, 0);
  EXPECT_EQ(plan.Trial(36).params.k, 1);
  EXPECT_EQ(plan.Trial(36).params.algorithm, "pso");
  EXPECT_EQ(plan.Trial(251).params.k, 6);
  // Repeats differ only in the repeat, and their seeds differ.
  EXPECT_NE(plan.Trial(0).params.seed, plan.Trial(1).params.seed);
}

TEST(SweepSpecTest, FixedParametersApplyToEveryTrial) {
  SpecText s;
  s.extra = R"(, "fixed": {"steps": 1500, "g2": 50.5})";
  const SweepPlan plan(Parse(s.str()));
  ASSERT_GT(plan.size(), 0u);
  for (std::uint64_t i = 0; i < plan.size(); ++i) {
    EXPECT_EQ(plan.Trial(i).params.steps, 1500);
    EXPECT_EQ(plan.Trial(i).params.g2, 50.5);
  }
}

// --- seeds -----------------------------------------------------------------

TEST(SweepSpecTest, SameTrialHasTheSameSeedInAnySweep) {
  SpecText one, two;
  one.grid = R"({"k": "all", "algorithm": ["pso"], "comm_range": [4]})";
  two.grid = R"({"k": "all", "algorithm": ["pso", "ecoli"], "comm_range": [4]})";
  const SweepPlan a(Parse(one.str())), b(Parse(two.str()));
  ASSERT_EQ(a.size(), 7u * 2);   // k 0..6, 2 repeats
  ASSERT_EQ(b.size(), 7u * 2 * 2);
  int matched = 0;
  for (std::uint64_t i = 0; i < a.size(); ++i) {
    const SweepTrial ta = a.Trial(i);
    for (std::uint64_t j = 0; j < b.size(); ++j) {
      const SweepTrial tb = b.Trial(j);
      if (Identity(ta) == Identity(tb)) {
        EXPECT_EQ(ta.params.seed, tb.params.seed) << Identity(ta);
        ++matched;
      } else {
        EXPECT_NE(ta.params.seed, tb.params.seed);
      }
    }
  }
  EXPECT_EQ(matched, 14);  // every pso trial of `a` is in `b`
}

TEST(SweepSpecTest, TrialSeedDependsOnEveryParameterButTheSeed) {
  TrialParams p;
  p.map = "cumberland";
  p.source = "open";
  p.n = 6;
  p.k = 2;
  const std::uint64_t s = TrialSeed(5, p, 0);
  EXPECT_EQ(TrialSeed(5, p, 0), s);
  TrialParams q = p;
  q.seed = 123456;  // the seed field itself is not an input
  EXPECT_EQ(TrialSeed(5, q, 0), s);
  EXPECT_NE(TrialSeed(6, p, 0), s);
  EXPECT_NE(TrialSeed(5, p, 1), s);
  q = p;
  q.comm_range = 2.5;
  EXPECT_NE(TrialSeed(5, q, 0), s);
  q = p;
  q.pm = !p.pm;
  EXPECT_NE(TrialSeed(5, q, 0), s);
  q = p;
  q.g1 = 0.2;  // not a Table 1 factor, still part of the trial
  EXPECT_NE(TrialSeed(5, q, 0), s);
  q = p;
  q.source = "corner";
  EXPECT_NE(TrialSeed(5, q, 0), s);
  // Parameters added later change the seed only away from their default.
  q = p;
  q.stand_still = "never";
  EXPECT_NE(TrialSeed(5, q, 0), s);
  q = p;
  q.ecoli_first_heading = "random";
  EXPECT_NE(TrialSeed(5, q, 0), s);
  q = p;
  q.return_target = "path";
  EXPECT_NE(TrialSeed(5, q, 0), s);
}

constexpr std::uint64_t kSeedBeforeLateParameters = 9704818458611897047ULL;

TEST(SweepSpecTest, LaterParametersAtTheirDefaultKeepTheOldSeed) {
  // The seed of this trial before stand_still, ecoli_first_heading and
  // return_target existed (computed at commit 344916d); adding them at their
  // defaults must not move it, or every committed sweep's trials would change.
  TrialParams p;
  p.map = "cumberland";
  p.source = "open";
  p.n = 6;
  p.k = 2;
  EXPECT_EQ(TrialSeed(5, p, 0), kSeedBeforeLateParameters);
}

// --- k and numeric ranges -------------------------------------------------

TEST(SweepSpecTest, KAllGivesZeroToNForEachN) {
  SpecText s;
  s.maps = R"([{"map": "cumberland", "n": [2, 3], "sources": ["open"]}])";
  s.grid = R"({"k": "all"})";
  const SweepPlan plan(Parse(s.str()));
  // n = 2: k 0..2 (3), n = 3: k 0..3 (4); 2 repeats each.
  ASSERT_EQ(plan.size(), (3u + 4u) * 2);
  std::vector<std::pair<int, int>> nk;
  for (std::uint64_t i = 0; i < plan.size(); i += 2) nk.emplace_back(plan.Trial(i).params.n, plan.Trial(i).params.k);
  EXPECT_EQ(nk, (std::vector<std::pair<int, int>>{{2, 0}, {2, 1}, {2, 2}, {3, 0}, {3, 1}, {3, 2}, {3, 3}}));
}

TEST(SweepSpecTest, KListAndKRange) {
  SpecText s;
  s.grid = R"({"k": [5, 1]})";
  SweepSpec spec = Parse(s.str());
  EXPECT_FALSE(spec.k_all);
  EXPECT_EQ(spec.k, (std::vector<int>{5, 1}));  // spec order, not sorted
  SweepPlan plan(spec);
  EXPECT_EQ(plan.Trial(0).params.k, 5);
  EXPECT_EQ(plan.Trial(2).params.k, 1);

  s.grid = R"({"k": {"from": 0, "to": 4, "step": 2}})";
  EXPECT_EQ(Parse(s.str()).k, (std::vector<int>{0, 2, 4}));
  s.grid = R"({"k": {"from": 1, "to": 3}})";  // step defaults to 1
  EXPECT_EQ(Parse(s.str()).k, (std::vector<int>{1, 2, 3}));
  s.grid = R"({"k": {"from": 0, "to": 5, "step": 2}})";  // "to" need not be hit
  EXPECT_EQ(Parse(s.str()).k, (std::vector<int>{0, 2, 4}));
}

TEST(SweepSpecTest, NumericRangeWithFloatStep) {
  SpecText s;
  s.grid = R"({"k": [0], "comm_range": {"from": 1.5, "to": 2.5, "step": 0.25}})";
  const SweepSpec spec = Parse(s.str());
  const SweepAxis* axis = Axis(spec, "comm_range");
  ASSERT_NE(axis, nullptr);
  EXPECT_EQ(axis->values, (std::vector<std::string>{"1.5", "1.75", "2", "2.25", "2.5"}));
  const SweepPlan plan(spec);
  EXPECT_EQ(plan.size(), 5u * 2);
  EXPECT_EQ(plan.Trial(4).params.comm_range, 2.0);
}

TEST(SweepSpecTest, NumericRangeValuesAreTheDecimalsTheUserWrote) {
  // 0.1 is not exact in binary: from + 2 * step is 0.30000000000000004, but
  // the range the user wrote is 0.1, 0.2, 0.3 — and a trial's comm range
  // (and its seed, and its CSV column) should be 0.3.
  SpecText s;
  s.grid = R"({"k": [0], "comm_range": {"from": 0.1, "to": 0.3, "step": 0.1}})";
  const SweepSpec spec = Parse(s.str());
  const SweepAxis* axis = Axis(spec, "comm_range");
  ASSERT_NE(axis, nullptr);
  EXPECT_EQ(axis->values, (std::vector<std::string>{"0.1", "0.2", "0.3"}));
}

TEST(SweepSpecTest, SourcesAllExpandsThroughTheLookup) {
  SpecText s;
  s.maps = R"([{"map": "office", "n": [4], "sources": "all"}])";
  s.grid = R"({"k": [1]})";
  const SweepSpec spec = Parse(s.str());
  ASSERT_EQ(spec.maps.size(), 1u);
  EXPECT_EQ(spec.maps[0].sources, (std::vector<std::string>{"open", "corner", "obstructed"}));
  // Without a catalog, "all" cannot be expanded.
  SweepSpec out;
  const std::vector<SpecError> errors = ValidateSweepSpec(s.str(), nullptr, &out);
  EXPECT_TRUE(HasError(errors, "/maps/0/sources", "\"all\""));
}

// --- validation ------------------------------------------------------------

TEST(SweepSpecTest, ValidSpecHasNoErrors) {
  SpecText s;
  const std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(errors.empty()) << Render(errors);
}

TEST(SweepSpecTest, ValidationListsEveryError) {
  SpecText s;
  s.maps = R"([{"map": "cumberland", "n": [12], "sources": ["open"]}])";
  s.grid = R"({"k": [13], "comm_range": [1, 2, -3]})";
  s.extra = R"(, "bogus": 1)";
  const std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/comm_range/2", "> 0"));
  EXPECT_TRUE(HasError(errors, "/grid/k", "13 exceeds N = 12"));
  EXPECT_TRUE(HasError(errors, "/bogus", "unknown key"));
  EXPECT_EQ(errors.size(), 3u) << Render(errors);

  // ParseSweepSpec: the same errors, one "path: message" per line.
  Result<SweepSpec> r = ParseSweepSpec(s.str(), kLookup);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), Status::Code::kInvalidArgument);
  const std::string& msg = r.status().message();
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 2) << msg;
  EXPECT_TRUE(Contains(msg, "/grid/comm_range/2: "));
  EXPECT_TRUE(Contains(msg, "/grid/k: 13 exceeds N = 12"));
  EXPECT_TRUE(Contains(msg, "/bogus: unknown key"));
  std::size_t start = 0;
  while (start < msg.size()) {
    const std::size_t end = std::min(msg.find('\n', start), msg.size());
    EXPECT_EQ(msg[start], '/') << msg.substr(start, end - start);
    start = end + 1;
  }
}

TEST(SweepSpecTest, MissingRequiredMembers) {
  const std::vector<SpecError> errors = Errors("{}");
  for (const char* path : {"/name", "/base_seed", "/repeats", "/grid", "/maps"}) {
    EXPECT_TRUE(HasError(errors, path, "required")) << path;
  }
  SpecText s;
  s.grid = R"({"algorithm": ["pso"]})";
  EXPECT_TRUE(HasError(Errors(s.str()), "/grid/k", "required"));
  s = SpecText{};
  s.maps = R"([{"map": "cumberland", "sources": ["open"]}])";
  EXPECT_TRUE(HasError(Errors(s.str()), "/maps/0/n", "required"));
  s.maps = R"([{"n": [6], "sources": ["open"]}])";
  EXPECT_TRUE(HasError(Errors(s.str()), "/maps/0/map", "required"));
  s.maps = "[]";
  EXPECT_TRUE(HasError(Errors(s.str()), "/maps", "non-empty"));
}

TEST(SweepSpecTest, WrongTypes) {
  SpecText s;
  s.top = R"("name": 5, "base_seed": -1, "repeats": "3")";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasErrorUnder(errors, "/name"));
  EXPECT_TRUE(HasErrorUnder(errors, "/base_seed"));
  EXPECT_TRUE(HasErrorUnder(errors, "/repeats"));
  EXPECT_EQ(errors.size(), 3u) << Render(errors);

  s = SpecText{};
  s.top = R"("name": "t", "base_seed": 1.5, "repeats": 0)";
  errors = Errors(s.str());
  EXPECT_TRUE(HasErrorUnder(errors, "/base_seed"));
  EXPECT_TRUE(HasErrorUnder(errors, "/repeats"));

  s = SpecText{};
  s.grid = "[]";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid"));
  s = SpecText{};
  s.maps = R"({"map": "cumberland"})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/maps"));
  s.maps = "[5]";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/maps/0"));
  s.maps = R"([{"map": "cumberland", "n": "six", "sources": ["open"]}])";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/maps/0/n"));
  s.maps = R"([{"map": "cumberland", "n": [6], "sources": 3}])";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/maps/0/sources"));
  s = SpecText{};
  s.grid = R"({"k": [0], "pm": ["yes"]})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid/pm/0"));
  s.grid = R"({"k": [0], "comm_range": "far"})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid/comm_range"));
  s.grid = R"({"k": [0], "steps": [[100]]})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid/steps/0"));
  s.grid = R"({"k": [-1]})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid/k"));
  s.grid = R"({"k": [0], "c1": {"from": 1, "to": 0}})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid/c1"));
  s.grid = R"({"k": [0], "c1": {"from": 0, "to": 1, "step": 0}})";
  EXPECT_TRUE(HasError(Errors(s.str()), "/grid/c1/step", "> 0"));
  s = SpecText{};
  s.extra = R"(, "fixed": [1])";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/fixed"));
  s.extra = R"(, "fixed": {"steps": "many"})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/fixed/steps"));
}

TEST(SweepSpecTest, UnknownMapAndSource) {
  SpecText s;
  s.maps = R"([{"map": "x", "n": [6], "sources": ["open"]}])";
  Result<SweepSpec> r = ParseSweepSpec(s.str(), kLookup);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "/maps/0/map: unknown map 'x'"));

  s.maps = R"([{"map": "cumberland", "n": [6], "sources": ["open"]},
               {"map": "office", "n": [6], "sources": ["corner", "roof"]}])";
  const std::vector<SpecError> errors = Errors(s.str());
  ASSERT_TRUE(HasError(errors, "/maps/1/sources/1", "'roof'"));
  // The message names the sources the map does have.
  EXPECT_TRUE(HasError(errors, "/maps/1/sources/1", "open"));
  EXPECT_TRUE(HasError(errors, "/maps/1/sources/1", "corner"));
  EXPECT_TRUE(HasError(errors, "/maps/1/sources/1", "obstructed"));
  EXPECT_EQ(errors.size(), 1u) << Render(errors);
}

TEST(SweepSpecTest, UnknownAlgorithmAndParameter) {
  SpecText s;
  s.grid = R"({"k": [0], "algorithm": ["pso", "simulated_annealing"], "warp_speed": [1]})";
  const std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/algorithm/1", "simulated_annealing"));
  EXPECT_TRUE(HasError(errors, "/grid/warp_speed", "unknown"));
  EXPECT_EQ(errors.size(), 2u) << Render(errors);
}

TEST(SweepSpecTest, DuplicateJsonKeys) {
  SpecText s;
  s.grid = R"({"k": [0], "algorithm": ["pso"], "k": [1]})";
  EXPECT_TRUE(HasError(Errors(s.str()), "/grid/k", "duplicate key"));
  s = SpecText{};
  s.top = R"("name": "t", "base_seed": 7, "repeats": 2, "repeats": 3)";
  EXPECT_TRUE(HasError(Errors(s.str()), "/repeats", "duplicate key"));
  s = SpecText{};
  s.maps = R"([{"map": "cumberland", "n": [6], "sources": ["open"]},
               {"map": "cumberland", "map": "office", "n": [6], "sources": ["open"]}])";
  EXPECT_TRUE(HasError(Errors(s.str()), "/maps/1/map", "duplicate key"));
}

TEST(SweepSpecTest, PerMapParametersAndSeedAreNotGridAxes) {
  for (const char* name : {"map", "n", "source", "seed"}) {
    SpecText s;
    s.grid = std::string(R"({"k": [0], ")") + name + R"(": [1]})";
    EXPECT_TRUE(HasErrorUnder(Errors(s.str()), std::string("/grid/") + name)) << name;
  }
  for (const char* name : {"k", "n", "map", "seed"}) {
    SpecText s;
    s.extra = std::string(R"(, "fixed": {")") + name + R"(": 1})";
    EXPECT_TRUE(HasErrorUnder(Errors(s.str()), std::string("/fixed/") + name)) << name;
  }
}

TEST(SweepSpecTest, FixedValuesAreRangeChecked) {
  // A fixed value out of range would make every trial of the sweep fail at
  // run time; validation should refuse it like the same value in the grid.
  SpecText s;
  s.extra = R"(, "fixed": {"comm_range": -3})";
  EXPECT_TRUE(HasError(Errors(s.str()), "/fixed/comm_range", "> 0"));
  s.extra = R"(, "fixed": {"g1": 5})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/fixed/g1"));
}

TEST(SweepSpecTest, CombinationsNoTrialCanRunAreRefused) {
  // steps 100 with the default onset window 400..600: the anomaly would
  // start after the trial ends, so TrialParams::Validate refuses every such
  // trial ("onset_max: 600 must be before the last step (100)"). The spec
  // should be refused up front, not fail trial by trial at run time.
  SpecText s;
  s.grid = R"({"k": [0], "steps": [100, 2000]})";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasErrorUnder(errors, "/grid/steps")) << Render(errors);
  s.grid = R"({"k": [0]})";
  s.extra = R"(, "fixed": {"steps": 500})";
  errors = Errors(s.str());
  EXPECT_TRUE(HasErrorUnder(errors, "/fixed/steps")) << Render(errors);
  // The same steps with a fitting onset window are fine.
  s.extra = R"(, "fixed": {"steps": 500, "onset_min": 100, "onset_max": 200, "idleness_from": 50})";
  errors = Errors(s.str());
  EXPECT_TRUE(errors.empty()) << Render(errors);
}

TEST(SweepSpecTest, LongestTrialComesFromTheGridTheFixedValuesOrTheDefault) {
  SpecText s;
  LongestTrial l = LongestTrialOf(Parse(s.str()));
  EXPECT_EQ(l.steps, TrialParams{}.steps);
  EXPECT_EQ(l.path, "");
  s.extra = R"(, "fixed": {"steps": 1500})";
  l = LongestTrialOf(Parse(s.str()));
  EXPECT_EQ(l.steps, 1500);
  EXPECT_EQ(l.path, "/fixed/steps");
  s.extra = "";
  s.grid = R"({"k": [0], "steps": [3000, 90000, 2000]})";
  l = LongestTrialOf(Parse(s.str()));
  EXPECT_EQ(l.steps, 90000);
  EXPECT_EQ(l.path, "/grid/steps/1");
}

TEST(SweepSpecTest, RulesBetweenAxesAreCheckedBeyondAMillionCombinations) {
  // 1,000 steps x 1,100 onset_max values: 1.1 million combinations, of
  // which every one with onset_max >= steps cannot run. Each value is fine
  // on its own (against the defaults); only their combinations are not.
  SpecText s;
  s.grid = R"({"k": [0], "steps": {"from": 1000, "to": 1999}, "onset_max": {"from": 500, "to": 1599}})";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/onset_max",
                       "1599 must be before the last step (1000) (with onset_max = 1599, steps = 1000)"))
      << Render(errors);
  EXPECT_EQ(errors.size(), 1u) << Render(errors);
  // One onset_max short of the smallest steps everywhere: all 1.1 M are fine.
  s.grid = R"({"k": [0], "steps": {"from": 1000, "to": 1999}, "onset_max": {"from": 500, "to": 999}})";
  errors = Errors(s.str());
  EXPECT_TRUE(errors.empty()) << Render(errors);
}

TEST(SweepSpecTest, RulesBetweenAxesUseTheAxesValuesNotTheDefaults) {
  // steps 100 is fine when the onset window and idleness_from are axes
  // that fit it: no combination uses the defaults (onset 400..600).
  SpecText s;
  s.grid = R"({"k": [0], "steps": [2000, 100], "onset_min": [10], "onset_max": [50, 60], "idleness_from": [20]})";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(errors.empty()) << Render(errors);
  // A fixed value against an axis: the axis value that breaks it is named
  // by its index.
  s.grid = R"({"k": [0], "onset_max": [450, 600, 480]})";
  s.extra = R"(, "fixed": {"steps": 500})";
  errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/onset_max/1", "600 must be before the last step (500)")) << Render(errors);
  EXPECT_EQ(errors.size(), 1u) << Render(errors);
  // A rule whose named field is not an axis blames the axis that breaks it.
  s.grid = R"({"k": [0], "sensing_floor": [-95, -10]})";
  s.extra = "";
  errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/sensing_floor/1", "found_threshold: must not be below sensing_floor (-10)"))
      << Render(errors);
}

TEST(SweepSpecTest, EveryRuleBetweenFieldsIsCheckedOverTheGrid) {
  // Each rule of TrialParamRules, broken by one pair of axis values among
  // otherwise fine ones: the grid check finds it (k against n is per map).
  for (const ParamRule& rule : TrialParamRules()) {
    const std::string lower = rule.lower, upper = rule.upper;
    if (lower == "k" || upper == "n") continue;
    // Values that fit the defaults, and one pair that breaks the rule.
    TrialParams d;
    const double lo = std::strtod(FormatTrialParam(d, lower).c_str(), nullptr);
    const double up = std::strtod(FormatTrialParam(d, upper).c_str(), nullptr);
    ASSERT_LE(lo, up) << lower << " " << upper;
    const long long gap = static_cast<long long>(up - lo) + 1;
    SpecText s;
    s.grid = "{\"k\": [0], \"" + lower + "\": [" + FormatTrialParam(d, lower) + ", " +
             std::to_string(static_cast<long long>(lo) + gap) + "], \"" + upper + "\": [" +
             FormatTrialParam(d, upper) + "]}";
    const std::vector<SpecError> errors = Errors(s.str());
    EXPECT_FALSE(errors.empty()) << s.grid;
    EXPECT_TRUE(HasErrorUnder(errors, "/grid/")) << s.grid << "\n" << Render(errors);
  }
}

TEST(SweepSpecTest, DescriptionAndSpecSizeAreBounded) {
  SpecText s;
  s.extra = ", \"description\": \"" + std::string(kMaxDescriptionBytes, 'd') + "\"";
  EXPECT_TRUE(Errors(s.str()).empty());
  s.extra = ", \"description\": \"" + std::string(kMaxDescriptionBytes + 1, 'd') + "\"";
  EXPECT_TRUE(HasError(Errors(s.str()), "/description", "at most 10000 bytes, got 10001"));
  // The whole text too, whatever makes it long (here, whitespace).
  SweepLimits limits;
  limits.max_spec_bytes = 4096;
  s.extra = std::string(5000, ' ');
  const std::vector<SpecError> errors = Errors(s.str(), limits);
  ASSERT_EQ(errors.size(), 1u) << Render(errors);
  EXPECT_TRUE(HasError(errors, "", "over the limit of 4096"));
}

// Names refuse what a terminal or a page would not show as text: C0 and C1
// controls, and the invisible format characters (Unicode's category Cf:
// bidi marks, zero-width space and joiners, the BOM, U+180E...) that make
// two names that look alike differ. Descriptions refuse C0 and C1 controls
// but newline and tab.
TEST(SweepSpecTest, NamesRefuseControlAndFormatCharactersDescriptionsControls) {
  const std::vector<std::pair<std::string, std::string>> names = {
      {"\\u061C", "U+061C"}, {"\\u200B", "U+200B"}, {"\\uFEFF", "U+FEFF"}, {"\\u180E", "U+180E"},
      {"\\u200D", "U+200D"}, {"\\u00AD", "U+00AD"}, {"\\u2066", "U+2066"}, {"\\u202E", "U+202E"},
      {"\\u0600", "U+0600"}, {"\\uDB40\\uDC01", "U+E0001"}, {"\\u001B", "U+001B"}, {"\\u009B", "U+009B"},
      {"\\u2028", "U+2028"}, {"\\t", "U+0009"}};
  for (const auto& [escaped, code] : names) {
    SpecText s;
    s.top = R"("name": "a)" + escaped + R"(b", "base_seed": 7, "repeats": 2)";
    EXPECT_TRUE(HasError(Errors(s.str()), "/name", code)) << escaped;
  }
  // Letters of any script, marks that are letters' parts, and spaces are fine.
  for (const std::string fine : {"Büro – Flur 2", "\\u0645\\u0633\\u062D", "\\u0915\\u094D\\u0937", "a\\u00A0b"}) {
    SpecText s;
    s.top = R"("name": ")" + fine + R"(", "base_seed": 7, "repeats": 2)";
    EXPECT_TRUE(Errors(s.str()).empty()) << fine << "\n" << Render(Errors(s.str()));
  }

  for (const auto& [escaped, code] :
       std::vector<std::pair<std::string, std::string>>{{"\\u001B[2J", "U+001B"}, {"\\u0000", "U+0000"},
                                                        {"\\r", "U+000D"}, {"\\u007F", "U+007F"},
                                                        {"\\u009B31m", "U+009B"}}) {
    SpecText s;
    s.extra = R"(, "description": "x)" + escaped + R"(y")";
    EXPECT_TRUE(HasError(Errors(s.str()), "/description", code)) << escaped;
  }
  SpecText s;
  s.extra = R"(, "description": "two\nlines,\tand a tab; Persian \u0645\u200C\u06CC")";
  EXPECT_TRUE(Errors(s.str()).empty()) << Render(Errors(s.str()));
  EXPECT_EQ(Parse(s.str()).description, "two\nlines,\tand a tab; Persian \u0645\u200C\u06CC");
}

TEST(SweepSpecTest, TrialLimit) {
  // 1 map x 1 n x 1 source x 2 k x 2 algorithms x 2 ranges x 2 repeats = 16.
  SpecText s;
  SweepLimits limits;
  limits.max_trials = 16;
  EXPECT_TRUE(Errors(s.str(), limits).empty());
  limits.max_trials = 15;
  EXPECT_TRUE(HasError(Errors(s.str(), limits), "", "16 trials"));

  // demo: 252 trials.
  limits.max_trials = 100;
  const std::vector<SpecError> errors = Errors(PresetSpecJson("demo").value_or(""), limits);
  EXPECT_TRUE(HasError(errors, "", "252"));
  EXPECT_TRUE(HasError(errors, "", "100"));
}

TEST(SweepSpecTest, InvalidJsonReportsLineAndColumn) {
  // The ',' is the 11th character of line 2.
  const std::vector<SpecError> errors = Errors("{\n  \"name\": ,\n}");
  ASSERT_EQ(errors.size(), 1u) << Render(errors);
  EXPECT_TRUE(Contains(errors[0].message, "line 2, column 11"));
  Result<SweepSpec> r = ParseSweepSpec("{\n  \"name\": ,\n}", kLookup);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(Contains(r.status().message(), "line 2"));
  EXPECT_FALSE(Errors("[1, 2]").empty());  // valid JSON, not an object
}

TEST(SweepSpecTest, RepeatedValuesAreRefused) {
  SpecText s;
  s.grid = R"({"k": [0], "algorithm": ["pso", "ecoli", "pso"]})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid/algorithm"));
  s.grid = R"({"k": [0], "comm_range": [4, 4.0]})";  // the same number twice
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid/comm_range"));
  s = SpecText{};
  s.maps = R"([{"map": "cumberland", "n": [6, 6], "sources": ["open"]}])";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/maps/0/n"));
  s.maps = R"([{"map": "cumberland", "n": [6], "sources": ["open", "open"]}])";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/maps/0/sources/1"));
}

TEST(SweepSpecTest, RepeatedKValuesAreRefused) {
  // k [1, 1] would run every k = 1 trial twice with the same seed.
  SpecText s;
  s.grid = R"({"k": [1, 1]})";
  EXPECT_TRUE(HasErrorUnder(Errors(s.str()), "/grid/k"));
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

TEST(SweepSpecPatrolAxis, AListOfStrategiesIsAnAxisOfThePatrolParameter) {
  SpecText s;
  s.grid = R"({"k": [0], "patrol": ["sebs"]})";
  const SweepPlan plan(Parse(s.str()));
  ASSERT_EQ(plan.size(), 2u);  // one value, two repeats
  EXPECT_EQ(plan.Trial(0).params.patrol, "sebs");
}

TEST(SweepSpecPatrolAxis, AllListsEveryRegisteredStrategyInRegistryOrder) {
  SpecText s;
  s.grid = R"({"k": [0], "patrol": "all"})";
  const SweepSpec spec = Parse(s.str());
  const auto axis = std::find_if(spec.axes.begin(), spec.axes.end(),
                                 [](const SweepAxis& a) { return a.param == "patrol"; });
  ASSERT_NE(axis, spec.axes.end());
  EXPECT_EQ(axis->values, PatrolStrategyList());
  const SweepPlan plan(spec);
  EXPECT_EQ(plan.size(), 2 * PatrolStrategyList().size());
  std::set<std::string> seen;
  for (std::uint64_t i = 0; i < plan.size(); ++i) seen.insert(plan.Trial(i).params.patrol);
  EXPECT_EQ(seen.size(), PatrolStrategyList().size());
}

TEST(SweepSpecPatrolAxis, BadValuesAreNamedByTheirPath) {
  SpecText s;
  s.grid = R"({"k": [0], "patrol": "every"})";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/patrol", "must be \"all\" or a list of strategies (known: " + PatrolStrategyNames()));
  EXPECT_TRUE(HasError(errors, "/grid/patrol", "'every'"));
  s.grid = R"({"k": [0], "patrol": ["sebs", "nope"]})";
  errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/patrol/1", "unknown 'nope'"));
  s.grid = R"({"k": [0], "patrol": "all"})";
  s.extra = R"(, "fixed": {"patrol": "sebs"})";
  errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/patrol", "also set in /fixed/patrol"));
}

TEST(SweepSpecPatrolAxis, InterferenceDistanceMeasuresOnlyAndNeverMovesASeed) {
  // It changes no trial, so a trial measured with it is the trial measured
  // without: the same seed at every value.
  SpecText s;
  s.grid = R"({"k": [0]})";
  const SweepPlan plain(Parse(s.str()));
  for (const char* d : {"2", "3", "0"}) {
    s.extra = std::string(R"(, "fixed": {"interference_distance": )") + d + "}";
    const SweepPlan measured(Parse(s.str()));
    EXPECT_EQ(plain.Trial(0).params.seed, measured.Trial(0).params.seed) << d;
  }
  s.extra = R"(, "fixed": {"interference_distance": -1})";
  EXPECT_TRUE(HasError(Errors(s.str()), "/fixed/interference_distance", "[0, 1000]"));
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// --- variants ------------------------------------------------------------

// The issue's shape, small: static splits beside two adaptive policies over
// their own parameters and initial k, on two team sizes and two sources.
SpecText VariantSpec() {
  SpecText s;
  s.maps = R"([{"map": "cumberland", "n": [3, 4], "sources": ["open", "corner"]}])";
  s.grid = R"({"k": "all", "comm_range": [1.5, "global"], "pm": [true, false]})";
  s.extra = R"(, "variants": [
    {"roles": "static"},
    {"roles": "give-up", "give_up_after": [100, 300], "k": [2, 3]},
    {"roles": "recruit", "recruit_rssi": [-60, -45], "recruit_cap": 2, "k": [0, 2]}])";
  return s;
}

// Every trial of a spec, enumerated the long way: maps, n, sources, then
// each variant, k, the axes (the grid's and the variant's) in name order
// with the last fastest, then the repeat.
std::vector<std::string> BruteForce(const SweepSpec& spec) {
  std::vector<std::string> out;
  std::vector<SweepVariant> vars = spec.variants;
  if (vars.empty()) vars.push_back({});
  for (const SweepMap& m : spec.maps) {
    for (int n : m.n) {
      for (const std::string& source : m.sources) {
        for (const SweepVariant& var : vars) {
          std::vector<int> ks = var.has_k ? var.k : spec.k;
          if (var.has_k ? var.k_all : spec.k_all) {
            ks.clear();
            for (int k = 0; k <= n; ++k) ks.push_back(k);
          }
          std::vector<SweepAxis> axes = spec.axes;
          axes.insert(axes.end(), var.axes.begin(), var.axes.end());
          std::sort(axes.begin(), axes.end(), [](const SweepAxis& a, const SweepAxis& b) { return a.param < b.param; });
          for (int k : ks) {
            std::vector<std::size_t> digit(axes.size(), 0);
            for (;;) {
              for (int r = 0; r < spec.repeats; ++r) {
                SweepTrial t;
                for (const auto& [name, value] : spec.fixed) SetTrialParam(t.params, name, value);
                t.params.map = m.map;
                t.params.n = n;
                t.params.source = source;
                t.params.k = k;
                for (std::size_t a = 0; a < axes.size(); ++a) SetTrialParam(t.params, axes[a].param, axes[a].values[digit[a]]);
                t.repeat = r;
                out.push_back(Identity(t));
              }
              std::size_t a = axes.size();
              while (a > 0 && ++digit[a - 1] == axes[a - 1].values.size()) digit[--a] = 0;
              if (a == 0) break;
            }
          }
        }
      }
    }
  }
  return out;
}

TEST(SweepSpecVariants, CountIsTheSumOverVariants) {
  const SweepPlan plan(Parse(VariantSpec().str()));
  // Per (n, source), 2 comm ranges x 2 PM x 2 repeats = 8 trials per k and
  // value of a variant's own axes:
  //   static: k 0..n              -> (n + 1) x 8
  //   give-up: 2 k x 2 give_up_after -> 4 x 8
  //   recruit: 2 k x 2 recruit_rssi  -> 4 x 8
  // n = 3: 4 + 4 + 4 = 12 x 8 = 96 per source; n = 4: 13 x 8 = 104.
  ASSERT_EQ(plan.blocks().size(), 2u);
  EXPECT_EQ(plan.blocks()[0].count, 2u * 96);
  EXPECT_EQ(plan.blocks()[1].first, 2u * 96);
  EXPECT_EQ(plan.blocks()[1].count, 2u * 104);
  EXPECT_EQ(plan.size(), 2u * 96 + 2u * 104);
  EXPECT_EQ(plan.VariantSize(0), 2u * 4 * 8 + 2u * 5 * 8);
  EXPECT_EQ(plan.VariantSize(1), 4u * 4 * 8);
  EXPECT_EQ(plan.VariantSize(2), 4u * 4 * 8);
  EXPECT_EQ(plan.VariantSize(0) + plan.VariantSize(1) + plan.VariantSize(2), plan.size());
  // The trial limit counts the same sum.
  SweepLimits limits;
  limits.max_trials = plan.size();
  EXPECT_TRUE(Errors(VariantSpec().str(), limits).empty());
  limits.max_trials = plan.size() - 1;
  EXPECT_TRUE(HasError(Errors(VariantSpec().str(), limits), "", std::to_string(plan.size()) + " trials"));
}

TEST(SweepSpecVariants, EveryIndexDecodesAsTheBruteForceEnumeration) {
  const SweepSpec spec = Parse(VariantSpec().str());
  const SweepPlan plan(spec);
  const std::vector<std::string> want = BruteForce(spec);
  ASSERT_EQ(want.size(), plan.size());
  std::set<std::uint64_t> seeds;
  for (std::uint64_t i = 0; i < plan.size(); ++i) {
    const SweepTrial t = plan.Trial(i);
    ASSERT_EQ(Identity(t), want[i]) << "index " << i;
    EXPECT_EQ(t.params.seed, TrialSeed(spec.base_seed, t.params, t.repeat)) << "index " << i;
    EXPECT_TRUE(t.params.Validate().ok()) << i << ": " << t.params.Validate().message();
    seeds.insert(t.params.seed);
  }
  EXPECT_EQ(seeds.size(), plan.size());
  // Backwards too (no trial from the cache of another configuration).
  for (std::uint64_t i = plan.size(); i-- > 0;) ASSERT_EQ(Identity(plan.Trial(i)), want[i]) << "index " << i;
  // Spot checks of the order: the first trials are the static variant's
  // at k = 0; within n = 3, source open, give-up starts after static's
  // 4 k x 8 trials.
  EXPECT_EQ(plan.Trial(0).params.roles, "static");
  EXPECT_EQ(plan.Trial(0).params.k, 0);
  const SweepTrial g = plan.Trial(32);
  EXPECT_EQ(g.params.roles, "give-up");
  EXPECT_EQ(g.params.k, 2);
  EXPECT_EQ(g.params.give_up_after, 100);
  EXPECT_EQ(g.params.source, "open");
  EXPECT_EQ(g.repeat, 0);
  EXPECT_EQ(plan.Trial(96).params.source, "corner");
  EXPECT_EQ(plan.Trial(96).params.roles, "static");
  // A variant's single value applies to all its trials.
  for (std::uint64_t i = 64; i < 96; ++i) {
    EXPECT_EQ(plan.Trial(i).params.roles, "recruit");
    EXPECT_EQ(plan.Trial(i).params.recruit_cap, 2);
  }
}

TEST(SweepSpecVariants, ASpecOfOneEmptyVariantExpandsAsTheGridAlone) {
  SpecText plain;
  plain.grid = R"({"k": "all", "algorithm": ["pso", "ecoli"], "comm_range": [2.5, "global"]})";
  SpecText one = plain;
  one.extra = R"(, "variants": [{}])";
  const SweepPlan a(Parse(plain.str())), b(Parse(one.str()));
  ASSERT_EQ(a.size(), b.size());
  for (std::uint64_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(Identity(a.Trial(i)), Identity(b.Trial(i))) << i;
    ASSERT_EQ(a.Trial(i).params.seed, b.Trial(i).params.seed) << i;
  }
  // And no variants at all is one arm: VariantSize(0) is the whole sweep.
  EXPECT_EQ(a.VariantSize(0), a.size());
  EXPECT_TRUE(a.spec().variants.empty());
}

TEST(SweepSpecVariants, PresetsDecodeAsTheBruteForceEnumeration) {
  // The presets have no variants: expansion is the plain grid's, index for
  // index (the paper preset's indices are also pinned above and by the
  // trial goldens).
  for (const char* name : {"demo", "paper"}) {
    const SweepPlan plan = Preset(name);
    const std::vector<std::string> want = BruteForce(plan.spec());
    ASSERT_EQ(want.size(), plan.size()) << name;
    for (std::uint64_t i = 0; i < plan.size(); i += (plan.size() > 1000 ? 37 : 1)) {
      ASSERT_EQ(Identity(plan.Trial(i)), want[i]) << name << " " << i;
    }
  }
}

TEST(SweepSpecVariants, ATrialHasTheSeedItHasInAPlainGrid) {
  const SweepPlan variants(Parse(VariantSpec().str()));
  // The same trials as three plain grids: roles and the policies'
  // parameters as axes or fixed values.
  SpecText st = VariantSpec(), gu = VariantSpec(), rc = VariantSpec();
  st.extra = "";
  gu.grid = R"({"k": [2, 3], "comm_range": [1.5, "global"], "pm": [true, false], "give_up_after": [100, 300]})";
  gu.extra = R"(, "fixed": {"roles": "give-up"})";
  rc.grid = R"({"k": [0, 2], "comm_range": [1.5, "global"], "pm": [true, false], "recruit_rssi": [-60, -45],
                "roles": ["recruit"]})";
  rc.extra = R"(, "fixed": {"recruit_cap": 2})";
  std::map<std::string, std::uint64_t> plain;
  for (const SpecText* s : {&st, &gu, &rc}) {
    const SweepPlan p(Parse(s->str()));
    for (std::uint64_t i = 0; i < p.size(); ++i) plain.emplace(Identity(p.Trial(i)), p.Trial(i).params.seed);
  }
  ASSERT_EQ(plain.size(), variants.size());
  for (std::uint64_t i = 0; i < variants.size(); ++i) {
    const SweepTrial t = variants.Trial(i);
    const auto it = plain.find(Identity(t));
    ASSERT_NE(it, plain.end()) << Identity(t);
    EXPECT_EQ(t.params.seed, it->second) << Identity(t);
  }
}

TEST(SweepSpecVariants, ErrorsNameTheirPaths) {
  SpecText s = VariantSpec();
  // A value a parameter refuses, by its index; a single value, by its key.
  s.extra = R"(, "variants": [{"roles": "static"}, {"roles": "give-up", "give_up_after": [0, 300]},
                               {"roles": "nope"}])";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/variants/1/give_up_after/0", "must be >= 1 step")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/variants/2/roles", "unknown 'nope'")) << Render(errors);
  EXPECT_EQ(errors.size(), 2u) << Render(errors);
  // A parameter of the grid or the fixed ones: both paths named.
  s.extra = R"(, "fixed": {"recruit_cap": 2}, "variants": [{"pm": true}, {"recruit_cap": [1, 3]}])";
  errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/variants/0/pm", "also set in /grid/pm")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/variants/1/recruit_cap", "also set in /fixed/recruit_cap")) << Render(errors);
  // Unknown parameters, per-map ones, the seed, empty and repeated lists.
  s.extra = R"(, "variants": [{"warp": 1}, {"n": [3]}, {"seed": 4}, {"give_up_after": []},
                               {"give_up_after": [100, 100]}, {"give_up_after": null}])";
  errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/variants/0/warp", "unknown parameter")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/variants/1/n", "per map")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/variants/2/seed", "base_seed")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/variants/3/give_up_after", "at least one value")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/variants/4/give_up_after", "listed twice")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/variants/5/give_up_after", "must be a value")) << Render(errors);
  // The shape of /variants itself.
  s.extra = R"(, "variants": [])";
  EXPECT_TRUE(HasError(Errors(s.str()), "/variants", "non-empty list"));
  s.extra = R"(, "variants": {"roles": "static"})";
  EXPECT_TRUE(HasError(Errors(s.str()), "/variants", "non-empty list"));
  s.extra = R"(, "variants": [{"roles": "static"}, "give-up"])";
  EXPECT_TRUE(HasError(Errors(s.str()), "/variants/1", "must be an object"));
  s.extra = R"(, "variants": [{"roles": "static", "roles": "recruit"}])";
  EXPECT_TRUE(HasError(Errors(s.str()), "/variants/0/roles", "duplicate key"));
}

TEST(SweepSpecVariants, AVariantsKIsCheckedAgainstEveryN) {
  SpecText s = VariantSpec();  // n 3 and 4
  s.extra = R"(, "variants": [{"roles": "static"}, {"roles": "give-up", "k": [2, 4]}, {"roles": "recruit", "k": "x"}])";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/variants/1/k", "4 exceeds N = 3 (/maps/0/n, map cumberland)")) << Render(errors);
  EXPECT_TRUE(HasErrorUnder(errors, "/variants/2/k")) << Render(errors);
  // /grid/k is checked only when a variant uses it: here none does.
  s.grid = R"({"k": [4], "pm": [true, false]})";
  s.extra = R"(, "variants": [{"roles": "static", "k": [0, 3]}, {"roles": "give-up", "k": 1}])";
  errors = Errors(s.str());
  EXPECT_TRUE(errors.empty()) << Render(errors);
  const SweepPlan plan(Parse(s.str()));
  EXPECT_EQ(plan.size(), 2u * 2 * 3 * 2 * 2);  // 2 n x 2 sources x 3 k x 2 PM x 2 repeats
  for (std::uint64_t i = 0; i < plan.size(); ++i) EXPECT_NE(plan.Trial(i).params.k, 4);
  s.extra = R"(, "variants": [{"roles": "static", "k": [0, 3]}, {"roles": "give-up"}])";
  EXPECT_TRUE(HasError(Errors(s.str()), "/grid/k", "4 exceeds N = 3"));
}

TEST(SweepSpecVariants, RulesBetweenParametersHoldInEachVariant) {
  SpecText s;
  s.grid = R"({"k": [0]})";
  // steps 100 breaks the default onset window, in the variant that has it.
  s.extra = R"(, "variants": [{"steps": [2000, 100]}, {"steps": 100, "onset_min": 10, "onset_max": 50,
                                                         "idleness_from": 20}])";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/variants/0/steps/1", "must be before the last step (100)")) << Render(errors);
  ASSERT_FALSE(errors.empty());
  for (const SpecError& e : errors) EXPECT_EQ(e.path, "/variants/0/steps/1") << Render(errors);
  // A grid axis against a variant's: the grid's value is blamed, in that
  // variant only.
  s.grid = R"({"k": [0], "onset_max": [450, 500]})";
  s.extra = R"(, "variants": [{"steps": [2000]}, {"steps": 480}])";
  errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/onset_max/1", "500 must be before the last step (480)")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/grid/onset_max/1", "in /variants/1")) << Render(errors);
  EXPECT_EQ(errors.size(), 1u) << Render(errors);
  // A breach of the grid alone is listed once, not per variant: steps 100
  // breaks two rules (onset_max < steps, idleness_from <= steps).
  s.grid = R"({"k": [0], "steps": [2000, 100]})";
  s.extra = R"(, "variants": [{"roles": "static"}, {"roles": "give-up"}])";
  errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/grid/steps/1", "onset_max")) << Render(errors);
  EXPECT_TRUE(HasError(errors, "/grid/steps/1", "idleness_from")) << Render(errors);
  EXPECT_EQ(errors.size(), 2u) << Render(errors);
}

TEST(SweepSpecVariants, VariantsThatShareATrialAreRefused) {
  SpecText s = VariantSpec();
  // Both give static trials at k = 2 (roles at its default in the second).
  s.extra = R"(, "variants": [{"roles": "static"}, {"give_up_after": [100, 300], "k": [2]}])";
  std::vector<SpecError> errors = Errors(s.str());
  EXPECT_TRUE(HasError(errors, "/variants/1", "shares trials with /variants/0 (k = 2, give_up_after = 300, roles = static)"))
      << Render(errors);
  // The same number written twice is the same value.
  s.extra = R"(, "variants": [{"roles": "recruit", "recruit_rssi": -60, "k": [2]},
                               {"roles": ["recruit"], "recruit_rssi": [-60.0], "k": [2, 3]}])";
  EXPECT_TRUE(HasError(Errors(s.str()), "/variants/1", "shares trials with /variants/0"));
  // Disjoint k, or any parameter apart, is fine.
  s.extra = R"(, "variants": [{"roles": "give-up", "k": [2]}, {"roles": "give-up", "k": [3]},
                               {"roles": "give-up", "give_up_after": 50, "k": [2]}])";
  errors = Errors(s.str());
  EXPECT_TRUE(errors.empty()) << Render(errors);
}

TEST(SweepSpecVariants, LongestTrialLooksInVariants) {
  SpecText s;
  s.grid = R"({"k": [0]})";
  s.extra = R"(, "variants": [{"roles": "static"}, {"roles": "give-up", "steps": [3000, 9000]}])";
  LongestTrial l = LongestTrialOf(Parse(s.str()));
  EXPECT_EQ(l.steps, 9000);
  EXPECT_EQ(l.path, "/variants/1/steps/1");
  s.extra = R"(, "variants": [{"roles": "static"}, {"roles": "give-up", "steps": 3000}])";
  l = LongestTrialOf(Parse(s.str()));
  EXPECT_EQ(l.steps, 3000);
  EXPECT_EQ(l.path, "/variants/1/steps");
  // Every variant with steps of its own: the default runs in none.
  s.extra = R"(, "variants": [{"roles": "static", "steps": 900}, {"roles": "give-up", "steps": 1000}])";
  l = LongestTrialOf(Parse(s.str()));
  EXPECT_EQ(l.steps, 1000);
  EXPECT_EQ(l.path, "/variants/1/steps");
  // A variant without steps runs the fixed value.
  s.extra = R"(, "fixed": {"roles": "give-up"}, "variants": [{"give_up_after": 10}, {"give_up_after": 20, "steps": 900}])";
  l = LongestTrialOf(Parse(s.str()));
  EXPECT_EQ(l.steps, TrialParams{}.steps);
  EXPECT_EQ(l.path, "");
}

}  // namespace
}  // namespace vigil
