// A fixed amount of trial work, for instruction counts: runs one
// of trial_bench's configurations with seeds 1..count on a world built once
// and prints a digest of the outcomes. Google Benchmark picks its own
// iteration counts, so its runs under callgrind differ in work from run to
// run; this does the same trials every time, so two builds' instruction
// counts (callgrind's `RunTrial` inclusive) compare directly, and the digest
// says the two builds computed the same outcomes.
//
// Run: valgrind --tool=callgrind build/bench/trial_count k0 20
//      (configurations: k6, k0, k12, office10, office20, k6hcpso,
//      office10ecoli); a third argument
//      names the patrol strategy (default sebs): trial_count k0 20 dtag;
//      a fourth the role policy (default static; "never" is recruit with a
//      cap of 0, which changes no role): trial_count k6 20 sebs give-up;
//      a fifth the initial number of searchers k instead of the
//      configuration's: trial_count k6 20 sebs static 9. It also prints the
//      trials' mean search robot-steps, so that the cost of a trial can be
//      set against the search work it did.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

#include "catalog/map_catalog.h"
#include "core/trial.h"

namespace vigil {
namespace {

struct Config {
  const char* name;
  const char* map;
  int n, k;
  const char* algorithm;
  double range;
  bool pm;
};

const Config kConfigs[] = {
    {"k6", "cumberland", 12, 6, "pso", 4.0, true},
    {"k0", "cumberland", 12, 0, "pso", 4.0, true},
    {"k12", "cumberland", 12, 12, "hcpso", TrialParams::kGlobal, false},
    {"office10", "office", 20, 10, "pso", 4.0, true},
    {"office20", "office", 20, 20, "ecoli", TrialParams::kGlobal, false},
    {"k6hcpso", "cumberland", 12, 6, "hcpso", 4.0, true},
    {"office10ecoli", "office", 20, 10, "ecoli", 4.0, true},
};

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

int Main(int argc, char** argv) {
  if (argc < 3 || argc > 6) {
    std::fprintf(stderr, "usage: trial_count k6|k0|k12|office10|office20|k6hcpso|office10ecoli COUNT [PATROL [ROLES [K]]]\n");
    return 2;
  }
  const Config* c = nullptr;
  for (const Config& x : kConfigs) {
    if (std::strcmp(x.name, argv[1]) == 0) c = &x;
  }
  if (!c) {
    std::fprintf(stderr, "trial_count: unknown configuration '%s'\n", argv[1]);
    return 2;
  }
  const int count = std::atoi(argv[2]);
  TrialParams p;
  p.map = c->map;
  p.n = c->n;
  p.k = c->k;
  p.algorithm = c->algorithm;
  p.comm_range = c->range;
  p.pm = c->pm;
  if (argc >= 4) p.patrol = argv[3];
  if (argc >= 5) {
    p.roles = argv[4];
    if (p.roles == "never") {
      p.roles = "recruit";
      p.recruit_cap = 0;
    }
  }
  if (argc == 6) p.k = std::atoi(argv[5]);
  auto b = MapCatalog({VIGIL_SHARED_MAPS_DIR, VIGIL_PROJECT_MAPS_DIR}).Load(c->map);
  if (!b.ok()) {
    std::fprintf(stderr, "%s\n", b.status().message().c_str());
    return 1;
  }
  auto w = TrialWorld::Make(b.value(), b.value()->sources().front(), p);
  if (!w.ok()) {
    std::fprintf(stderr, "%s\n", w.status().message().c_str());
    return 1;
  }
  double idleness = 0;
  long long ttf = 0;
  int found = 0;
  long long search_steps = 0;
  const double start = ThreadCpuSeconds();
  for (int s = 1; s <= count; ++s) {
    p.seed = s;
    auto r = RunTrial(*w.value(), p);
    if (!r.ok()) {
      std::fprintf(stderr, "%s\n", r.status().message().c_str());
      return 1;
    }
    idleness += r.value().idleness;
    ttf += r.value().ttf;
    found += r.value().found;
    search_steps += r.value().search_steps;
  }
  const double cpu = ThreadCpuSeconds() - start;
  std::printf("%s: %d trials, %.4f ms CPU per trial, idleness sum %.17g, ttf sum %lld, found %d, "
              "%.1f search robot-steps per trial\n",
              c->name, count, cpu * 1e3 / count, idleness, ttf, found, static_cast<double>(search_steps) / count);
  return 0;
}

}  // namespace
}  // namespace vigil

int main(int argc, char** argv) { return vigil::Main(argc, argv); }
