// Benchmark for the analysis budget (SPEC section 5): the analysis
// of 87,480 trials, 10,000-resample bootstrap included, <= 10 s on 2 cores.
// The table has the paper preset's exact structure (every (map, N, k,
// algorithm, range, PM, source, repeat)); outcomes are synthetic but shaped
// like real ones (more searchers: lower TTF, higher idleness). To time the
// analysis of a real table instead: `time vigil analyze paper.csv`.
// Run: build/bench/analysis_bench
#include <benchmark/benchmark.h>

#include <cmath>

#include "core/analysis.h"
#include "core/random.h"
#include "core/sweep_spec.h"

namespace vigil {
namespace {

std::vector<TrialRow> PaperShapedTable() {
  auto spec = ParseSweepSpec(*PresetSpecJson("paper"), [](const std::string&) {
    return std::optional<std::vector<std::string>>({"open", "corner", "obstructed"});
  });
  const SweepPlan plan(spec.value());
  Rng rng(7);
  std::vector<TrialRow> rows;
  rows.reserve(plan.size());
  for (std::uint64_t i = 0; i < plan.size(); ++i) {
    const SweepTrial t = plan.Trial(i);
    TrialResult r;
    const double share = static_cast<double>(t.params.k) / t.params.n;
    r.idleness = 30 + 20 * share + 10 * rng.Uniform();
    r.found = t.params.k > 0 && rng.Uniform() < 0.9;
    r.ttf = r.found ? static_cast<int>(50 + 400 * (1 - share) * rng.Uniform()) : 1500;
    rows.push_back(MakeTrialRow(t.params, t.repeat, r));
  }
  return rows;
}

void BM_AnalyzePaper(benchmark::State& state) {
  static const std::vector<TrialRow> rows = PaperShapedTable();
  AnalysisOptions o;
  o.bootstrap = static_cast<int>(state.range(0));
  o.threads = 2;
  for (auto _ : state) {
    AnalysisReport r = Analyze(rows, o);
    benchmark::DoNotOptimize(r.points.data());
  }
  state.counters["trials"] = static_cast<double>(rows.size());
}
BENCHMARK(BM_AnalyzePaper)->Arg(0)->Arg(10000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace vigil

BENCHMARK_MAIN();
