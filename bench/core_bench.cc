// Benchmarks for the map and planner budgets (SPEC section 5):
//   - Cumberland signal map of one source: <= 0.25 s on one core;
//   - one A* query between far corners of Cumberland: <= 2 ms;
//   - and what a map load adds for the planner: its jump table.
// Run: build/bench/core_bench   (figures go in docs/PERFORMANCE.md)
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include "catalog/map_catalog.h"
#include "core/path_planner.h"
#include "core/signal_map.h"

namespace vigil {
namespace {

std::shared_ptr<const MapBundle> Load(const char* name) {
  auto b = MapCatalog({VIGIL_SHARED_MAPS_DIR, VIGIL_PROJECT_MAPS_DIR}).Load(name);
  if (!b.ok()) {
    std::fprintf(stderr, "%s\n", b.status().message().c_str());
    std::abort();
  }
  return b.value();
}

void BM_SignalMap(benchmark::State& state, const char* map, const char* source) {
  auto b = Load(map);
  const Point p = b->grid().cell_center(b->FindSource(source)->cell);
  for (auto _ : state) {
    auto m = SignalMap::Compute(b->grid(), p);
    benchmark::DoNotOptimize(m.value().values().data());
  }
}
BENCHMARK_CAPTURE(BM_SignalMap, cumberland_open, "cumberland", "open")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SignalMap, cumberland_corner, "cumberland", "corner")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SignalMap, cumberland_obstructed, "cumberland", "obstructed")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SignalMap, office_obstructed, "office", "obstructed")->Unit(benchmark::kMillisecond);

// The two patrol nodes of a map that lie furthest apart by path length: the
// far corners a robot can actually stand in.
std::pair<Cell, Cell> FarthestNodes(const MapBundle& b, PathPlanner& planner) {
  std::pair<Cell, Cell> best;
  double longest = -1;
  const auto& nodes = b.graph().nodes;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    for (std::size_t j = i + 1; j < nodes.size(); ++j) {
      const GridPath p = planner.Plan(nodes[i].cell, nodes[j].cell);
      if (p.length_cells > longest) {
        longest = p.length_cells;
        best = {nodes[i].cell, nodes[j].cell};
      }
    }
  }
  return best;
}

void BM_AStarFarCorners(benchmark::State& state, const char* map) {
  auto b = Load(map);
  PathPlanner planner(b->grid(), &b->free_space());
  const auto [from, to] = FarthestNodes(*b, planner);
  GridPath p;
  for (auto _ : state) {
    p = planner.Plan(from, to);
    benchmark::DoNotOptimize(p.cells.data());
  }
  state.counters["path_m"] = p.length_cells * b->grid().resolution();
  state.counters["expanded"] = p.expanded;
}
BENCHMARK_CAPTURE(BM_AStarFarCorners, cumberland, "cumberland")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_AStarFarCorners, office, "office")->Unit(benchmark::kMicrosecond);

// The planner's jump table, built once per map when it is loaded.
void BM_JumpTable(benchmark::State& state, const char* map) {
  auto b = Load(map);
  for (auto _ : state) {
    JumpTable t(b->grid());
    benchmark::DoNotOptimize(&t);
  }
  state.counters["MB"] = 16.0 * b->grid().cell_count() / 1e6;
}
BENCHMARK_CAPTURE(BM_JumpTable, cumberland, "cumberland")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_JumpTable, office, "office")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vigil

BENCHMARK_MAIN();
