// Queue throughput through vigild: claim plus report, batched,
// with --workers simulated workers that run nothing. Each is a thread with
// its own gRPC channel and its own worker registration, as separate
// vigil-worker processes would be: it claims a batch, makes each trial's
// result without running it (a valid, never-found outcome of the trial as
// planned, so that vigild's checks accept it exactly as a real one) and
// reports them, then claims again, until a claim returns nothing. The
// figure is stored results per second of wall time, from the first claim to
// the last report; the results the simulated workers make themselves cost
// CPU on the same machine, which is what a worker does too (its trial aside).
// Run by bench/queue_bench.sh, which starts vigild and submits a sweep.
// Like vigil-worker, it speaks worker protocol 2: it claims ranges of
// trials, decodes them from their sweep's plan, and reports outcomes as
// numbers.
//   queue_bench --server ADDR [--workers 1] [--batch 100]
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <thread>
#include <vector>

#include "core/sweep_spec.h"
#include "proto/trial_result_proto.h"
#include "vigil/v1/vigil.grpc.pb.h"
#include "worker/worker.h"

namespace {

struct Totals {
  std::atomic<long long> stored{0}, refused{0}, claims{0};
  std::atomic<long long> claim_bytes{0}, report_bytes{0};  // protobuf payloads, both ways
  std::atomic<bool> failed{false};
};

// A result for trial `index` of sweep `sweep_id` that vigild stores: the
// outcome of a trial in which nobody ever found the source or searched, no
// robot changed role, and every node of its map (`nodes`: map -> node
// count, as vigild lists them; vigild
// refuses any other count) had idleness 1, as numbers.
void MakeResult(std::int64_t sweep_id, std::int64_t index, const vigil::TrialParams& p,
                const std::map<std::string, std::string>& hashes, const std::map<std::string, int>& nodes,
                vigil::v1::TrialResult& out) {
  const auto known = hashes.find(p.map);
  const std::string sha = known == hashes.end() ? "" : known->second;
  vigil::TrialResult r;
  r.idleness = 1;
  r.max_idleness = 1;
  if (const auto n = nodes.find(p.map); n != nodes.end()) r.node_idleness.assign(static_cast<std::size_t>(n->second), 1.0);
  r.onset = p.onset_min;
  r.found = false;
  r.ttf = p.steps - p.onset_min;
  r.robot_role_switches.assign(static_cast<std::size_t>(p.n), 0);  // one value per robot, as vigild checks
  r.robot_search_steps.assign(static_cast<std::size_t>(p.n), 0);
  vigil::FillTrialOutcome(sweep_id, index, r, sha, &out);
}

void SimulatedWorker(const std::string& server, int id, int batch, Totals& totals) {
  auto stub = vigil::v1::WorkerService::NewStub(grpc::CreateCustomChannel(
      server, grpc::InsecureChannelCredentials(), [id] {
        grpc::ChannelArguments args;
        args.SetInt("vigil.bench.worker", id);  // a channel (and connection) of its own
        args.SetMaxReceiveMessageSize(64 << 20);
        return args;
      }()));
  grpc::ClientContext rc;
  vigil::v1::RegisterWorkerRequest reg;
  reg.set_name("queue_bench-" + std::to_string(id));
  reg.set_threads(1);
  reg.set_protocol_version(vigil::v1::WORKER_PROTOCOL_RANGES);
  vigil::v1::RegisterWorkerResponse worker;
  if (grpc::Status s = stub->RegisterWorker(&rc, reg, &worker); !s.ok()) {
    std::fprintf(stderr, "worker %d: RegisterWorker: %s\n", id, s.error_message().c_str());
    totals.failed = true;
    return;
  }
  std::map<std::string, std::string> sha;  // map -> vigild's hash
  std::map<std::string, int> nodes;        // map -> its node count
  {
    auto maps = vigil::v1::MapService::NewStub(grpc::CreateChannel(server, grpc::InsecureChannelCredentials()));
    grpc::ClientContext mc;
    vigil::v1::ListMapsResponse listed;
    if (grpc::Status s = maps->ListMaps(&mc, vigil::v1::ListMapsRequest(), &listed); !s.ok()) {
      std::fprintf(stderr, "worker %d: ListMaps: %s\n", id, s.error_message().c_str());
      totals.failed = true;
      return;
    }
    for (const auto& m : listed.maps()) nodes[m.name()] = m.nodes();
  }
  std::map<std::int64_t, std::shared_ptr<const vigil::SweepPlan>> plans;
  for (;;) {
    grpc::ClientContext cc;
    vigil::v1::ClaimTrialsRequest claim;
    claim.set_worker_id(worker.worker_id());
    claim.set_max_trials(batch);
    for (const auto& [sweep, plan] : plans) claim.add_planned_sweeps(sweep);
    vigil::v1::ClaimTrialsResponse claimed;
    if (grpc::Status s = stub->ClaimTrials(&cc, claim, &claimed); !s.ok()) {
      std::fprintf(stderr, "worker %d: ClaimTrials: %s\n", id, s.error_message().c_str());
      totals.failed = true;
      return;
    }
    ++totals.claims;
    totals.claim_bytes += static_cast<long long>(claimed.ByteSizeLong());
    if (claimed.ranges_size() == 0) return;
    for (const auto& [map, h] : claimed.map_sha256()) sha[map] = h;
    for (const auto& [sweep, source] : claimed.plans()) {
      auto plan = vigil::worker::PlanSweep(sweep, source);
      if (!plan.ok()) {
        std::fprintf(stderr, "worker %d: %s\n", id, plan.status().message().c_str());
        totals.failed = true;
        return;
      }
      plans[sweep] = plan.value();
    }
    vigil::v1::ReportResultsRequest report;
    report.set_worker_id(worker.worker_id());
    for (const auto& r : claimed.ranges()) {
      auto plan = plans.find(r.sweep_id());
      if (plan == plans.end()) {
        totals.failed = true;
        return;
      }
      for (std::int64_t i = r.first(); i < r.first() + r.count(); ++i) {
        const vigil::SweepTrial t = plan->second->Trial(static_cast<std::uint64_t>(i));
        MakeResult(r.sweep_id(), i, t.params, sha, nodes, *report.add_results());
      }
    }
    totals.report_bytes += static_cast<long long>(report.ByteSizeLong());
    grpc::ClientContext pc;
    vigil::v1::ReportResultsResponse stored;
    if (grpc::Status s = stub->ReportResults(&pc, report, &stored); !s.ok()) {
      std::fprintf(stderr, "worker %d: ReportResults: %s\n", id, s.error_message().c_str());
      totals.failed = true;
      return;
    }
    totals.stored += stored.stored();
    totals.refused += report.results_size() - stored.stored() - stored.duplicates();
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string server = "127.0.0.1:50051";
  int workers = 1;
  int batch = 100;
  CLI::App app{"vigild queue throughput: simulated workers that run nothing"};
  app.add_option("--server", server, "vigild's gRPC address");
  app.add_option("--workers", workers, "simulated workers, one thread and channel each")->check(CLI::Range(1, 1024));
  app.add_option("--batch", batch, "trials per claim")->check(CLI::Range(1, 10000));
  CLI11_PARSE(app, argc, argv);
  Totals totals;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  for (int i = 0; i < workers; ++i) threads.emplace_back(SimulatedWorker, server, i, batch, std::ref(totals));
  for (auto& t : threads) t.join();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double per = totals.stored > 0 ? 1.0 / static_cast<double>(totals.stored) : 0;
  std::printf("%lld trials claimed and reported through vigild in %.2f s: %.0f trials/s "
              "(%d workers, batch %d, %lld claims, %lld refused; %.0f + %.0f payload bytes per trial)\n",
              totals.stored.load(), s, totals.stored / s, workers, batch, totals.claims.load(),
              totals.refused.load(), static_cast<double>(totals.claim_bytes) * per,
              static_cast<double>(totals.report_bytes) * per);
  return totals.failed || totals.refused > 0 ? 1 : 0;
}
