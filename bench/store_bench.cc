// The store alone: the paper preset's 87,480 trials claimed and
// reported through ExperimentStore on a fresh SQLite file, in batches, with
// no gRPC and no worker, as vigild would call it: the part of a trial's
// queue cost that runs under the store's one lock (docs/SCALING.md, "s").
// Each result is a valid never-found outcome with `--nodes` per-node
// idlenesses (the paper's maps have 20-40 patrol nodes: a CSV line of about
// 600-750 bytes). Prints microseconds per trial for the claims, for making
// the results as vigild does (decoding the trial from the plan, writing its
// row and CSV line) and for the reports.
//   store_bench [--batch 1000] [--nodes 30] [--db /tmp/store_bench]
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "core/sweep_spec.h"
#include "core/trial_table.h"
#include "db/experiment_store.h"

int main(int argc, char** argv) {
  int batch = 1000, nodes = 30;
  std::string dir = (std::filesystem::temp_directory_path() / "vigil_store_bench").string();
  CLI::App app{"the store's claim and report cost per trial, without gRPC"};
  app.add_option("--batch", batch, "trials per claim and per report")->check(CLI::Range(1, 100000));
  app.add_option("--nodes", nodes, "per-node idlenesses in each result")->check(CLI::Range(0, 1000));
  app.add_option("--db", dir, "a scratch folder (emptied first)");
  CLI11_PARSE(app, argc, argv);
  std::filesystem::remove_all(dir);
  auto store = vigil::ExperimentStore::Open(dir + "/vigil.db");
  if (!store.ok()) {
    std::fprintf(stderr, "%s\n", store.status().message().c_str());
    return 1;
  }
  auto spec = vigil::ParseSweepSpec(*vigil::PresetSpecJson("paper"), [](const std::string&) {
    return std::optional<std::vector<std::string>>(std::vector<std::string>{"open", "corner", "obstructed"});
  });
  if (!spec.ok()) return 1;
  const vigil::SweepPlan plan(spec.value());
  vigil::ExperimentStore& s = *store.value();
  const std::int64_t sweep = s.CreateSweep("bench", "{}", static_cast<std::int64_t>(plan.size()), false, 1).value();
  const std::int64_t worker = s.RegisterWorker("bench", "here", 1, 1).value();
  const std::string sha(64, 'a');
  using clock = std::chrono::steady_clock;
  double claim = 0, make = 0, report = 0;
  long n = 0;
  for (std::int64_t now = 2;; ++now) {
    const auto t0 = clock::now();
    auto leases = s.Claim(worker, batch, 600'000, now);
    const auto t1 = clock::now();
    if (!leases.ok() || leases->empty()) break;
    std::vector<vigil::TrialOutcome> outcomes;
    outcomes.reserve(leases->size());
    for (const vigil::Lease& l : leases.value()) {
      const vigil::SweepTrial t = plan.Trial(static_cast<std::uint64_t>(l.index));
      vigil::TrialResult r;
      r.idleness = r.max_idleness = 123.45678901234567;
      r.node_idleness.assign(static_cast<std::size_t>(nodes), 123.45678901234567);
      r.onset = t.params.onset_min;
      r.ttf = t.params.steps - r.onset;
      vigil::TrialOutcome o;
      o.sweep_id = sweep;
      o.index = l.index;
      o.row = vigil::MakeTrialRow(t.params, t.repeat, r);
      o.row.map_sha256 = sha;
      o.csv_line = vigil::TrialCsvLine(t.index, t.params, t.repeat, r, sha);
      outcomes.push_back(std::move(o));
    }
    const auto t2 = clock::now();
    if (!s.Report(worker, outcomes, now).ok()) return 1;
    const auto t3 = clock::now();
    claim += std::chrono::duration<double>(t1 - t0).count();
    make += std::chrono::duration<double>(t2 - t1).count();
    report += std::chrono::duration<double>(t3 - t2).count();
    n += static_cast<long>(leases->size());
  }
  if (s.GetSweep(sweep)->done != static_cast<std::int64_t>(plan.size())) return 1;
  std::printf("%ld trials, batches of %d, %d nodes: claim %.2f us, make %.2f us, report %.2f us per trial; "
              "the store alone: %.0f trials/s\n",
              n, batch, nodes, claim / n * 1e6, make / n * 1e6, report / n * 1e6, n / (claim + report));
  std::filesystem::remove_all(dir);
  return 0;
}
