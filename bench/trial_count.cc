// A fixed amount of trial work, for instruction counts: runs one
// of trial_bench's configurations with seeds 1..count on a world built once
// and prints a digest of the outcomes. Google Benchmark picks its own
// iteration counts, so its runs under callgrind differ in work from run to
// run; this does the same trials every time, so two builds' instruction
// counts (callgrind's `RunTrial` inclusive) compare directly, and the digest
// says the two builds computed the same outcomes.
//
// Run: valgrind --tool=callgrind build/bench/trial_count k0 20
//      (configurations: k6, k0, k12, office10, office20); a third argument
//      names the patrol strategy (default sebs): trial_count k0 20 dtag;
//      a fourth the role policy (default static; "never" is recruit with a
//      cap of 0, which changes no role): trial_count k6 20 sebs give-up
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
};

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

int Main(int argc, char** argv) {
  if (argc < 3 || argc > 5) {
    std::fprintf(stderr, "usage: trial_count k6|k0|k12|office10|office20 COUNT [PATROL [ROLES]]\n");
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
  if (argc == 5) {
    p.roles = argv[4];
    if (p.roles == "never") {
      p.roles = "recruit";
      p.recruit_cap = 0;
    }
  }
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
  }
  const double cpu = ThreadCpuSeconds() - start;
  std::printf("%s: %d trials, %.4f ms CPU per trial, idleness sum %.17g, ttf sum %lld, found %d\n", c->name,
              count, cpu * 1e3 / count, idleness, ttf, found);
  return 0;
}

}  // namespace
}  // namespace vigil

int main(int argc, char** argv) { return vigil::Main(argc, argv); }
