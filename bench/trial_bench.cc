// Benchmarks for the trial budget (SPEC section 5): one Cumberland trial,
// N = 12, k = 6, PSO, 4 m, PM true, 2000 steps, <= 0.8 ms on one core
// (patrol only, k = 0: <= 0.5 ms). Each iteration runs a different seed
// (seed = iteration), as a sweep does; the world (signal map, routes) is
// built once, as in a worker.
// Run: build/bench/trial_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "catalog/map_catalog.h"
#include "core/patrol_strategy.h"
#include "core/trial.h"

namespace vigil {
namespace {

std::shared_ptr<const TrialWorld> World(const char* map, const TrialParams& p) {
  auto b = MapCatalog({VIGIL_SHARED_MAPS_DIR, VIGIL_PROJECT_MAPS_DIR}).Load(map);
  if (!b.ok()) {
    std::fprintf(stderr, "%s\n", b.status().message().c_str());
    std::abort();
  }
  auto w = TrialWorld::Make(b.value(), b.value()->sources().front(), p);
  if (!w.ok()) std::abort();
  return w.value();
}

void BM_Trial(benchmark::State& state, const char* map, int n, int k, const char* algorithm,
              double range, bool pm, const char* patrol = "sebs", const char* roles = "static") {
  TrialParams p;
  p.patrol = patrol;
  p.roles = roles;
  // "never": the recruit policy with a cap of 0, which changes no role but
  // runs the trial's adaptive path: the cost of the mechanism alone.
  if (std::string(roles) == "never") {
    p.roles = "recruit";
    p.recruit_cap = 0;
  }
  p.map = map;
  p.n = n;
  p.k = k;
  p.algorithm = algorithm;
  p.comm_range = range;
  p.pm = pm;
  const auto world = World(map, p);
  std::uint64_t seed = 0;
  int found = 0;
  double search_steps = 0;
  for (auto _ : state) {
    p.seed = ++seed;
    auto r = RunTrial(*world, p);
    if (!r.ok()) {  // a strategy that cannot patrol this team
      state.SkipWithError(r.status().message().c_str());
      return;
    }
    found += r.value().found;
    search_steps += r.value().search_steps;
    benchmark::DoNotOptimize(r.value().idleness);
  }
  state.counters["found_rate"] = static_cast<double>(found) / seed;
  // The search work a trial did (robot-steps in search): a search step
  // costs far more than a patrol step, which mostly replays a stored route.
  state.counters["search_steps"] = search_steps / seed;
}
BENCHMARK_CAPTURE(BM_Trial, cumberland_n12_k6_pso_4m_pm, "cumberland", 12, 6, "pso", 4.0, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Trial, cumberland_n12_k0_pso_4m_pm, "cumberland", 12, 0, "pso", 4.0, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Trial, cumberland_n12_k12_hcpso_global, "cumberland", 12, 12, "hcpso",
                  TrialParams::kGlobal, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Trial, office_n20_k10_pso_4m_pm, "office", 20, 10, "pso", 4.0, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Trial, office_n20_k20_ecoli_global, "office", 20, 20, "ecoli",
                  TrialParams::kGlobal, false)
    ->Unit(benchmark::kMillisecond);

// Patrol only (k = 0) on Cumberland, N = 12, as cumberland_n12_k0_pso_4m_pm,
// once per registered patrol strategy (BM_Patrol/NAME): the budget is each
// within 2x SEBS's time.
const bool kPatrolCases = [] {
  for (const std::string& name : PatrolStrategyList()) {
    benchmark::RegisterBenchmark(("BM_Patrol/cumberland_n12_k0/" + name).c_str(), [name](benchmark::State& state) {
      BM_Trial(state, "cumberland", 12, 0, "pso", 4.0, true, name.c_str());
    })->Unit(benchmark::kMillisecond);
  }
  return true;
}();

// Each role policy at its defaults beside static (BM_Roles/CASE/NAME), on
// the trial budget's case and on the paper's hardest (PM false, 1.5 m, all
// PSO searchers): the budget is each within 1.2x static's time. "never" is
// a policy that changes no role (recruit with a cap of 0): what the
// adaptive path costs when the team's work is static's. A policy that
// sends more robots to search does more work than its same-k twin; its
// static twin by work is the static split whose trials search as much
// (the search_steps counter): on the k6 case recruit's is k = 12
// (static-k12).
const bool kRoleCases = [] {
  for (const char* name : {"static", "never", "give-up", "recruit", "threshold", "threshold-learn"}) {
    const std::string policy = name;
    benchmark::RegisterBenchmark(("BM_Roles/cumberland_n12_k6_pso_4m_pm/" + policy).c_str(),
                                 [policy](benchmark::State& state) {
                                   BM_Trial(state, "cumberland", 12, 6, "pso", 4.0, true, "sebs", policy.c_str());
                                 })
        ->Unit(benchmark::kMillisecond);
    if (policy == "static") {
      benchmark::RegisterBenchmark("BM_Roles/cumberland_n12_k6_pso_4m_pm/static-k12", [](benchmark::State& state) {
        BM_Trial(state, "cumberland", 12, 12, "pso", 4.0, true, "sebs", "static");
      })->Unit(benchmark::kMillisecond);
    }
    benchmark::RegisterBenchmark(("BM_Roles/cumberland_n12_k12_pso_1.5m/" + policy).c_str(),
                                 [policy](benchmark::State& state) {
                                   BM_Trial(state, "cumberland", 12, 12, "pso", 1.5, false, "sebs", policy.c_str());
                                 })
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

// One trial per core: both threads share one world, as a worker's threads
// do. Run alone under /usr/bin/time -v to read the process's peak RSS.
void BM_TrialPerCore(benchmark::State& state) {
  static const TrialParams base = [] {
    TrialParams p;
    p.n = 12;
    p.k = 6;
    return p;
  }();
  static const auto world = World("cumberland", base);
  TrialParams p = base;
  std::uint64_t seed = 1000000ULL * state.thread_index();
  for (auto _ : state) {
    p.seed = ++seed;
    auto r = RunTrial(*world, p);
    benchmark::DoNotOptimize(r.value().idleness);
  }
}
BENCHMARK(BM_TrialPerCore)->Threads(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vigil

BENCHMARK_MAIN();
