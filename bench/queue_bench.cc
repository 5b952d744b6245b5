// Queue throughput through vigild (issue 5 budget: claim plus report,
// batched, >= 5,000 trials per second). Acts as a worker that runs nothing:
// it claims batches, reports a result for each trial straight away, and
// times how many trials per second pass through the server and its SQLite
// store. Run by bench/queue_bench.sh, which starts vigild on a scratch
// database and submits a sweep first.
//   queue_bench --server ADDR --sweep ID [--batch 100]
#include <grpcpp/grpcpp.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>

#include "vigil/v1/vigil.grpc.pb.h"

int main(int argc, char** argv) {
  std::string server = "127.0.0.1:50051";
  std::int64_t sweep = 1;
  int batch = 100;
  CLI::App app{"vigild queue throughput"};
  app.add_option("--server", server);
  app.add_option("--sweep", sweep);
  app.add_option("--batch", batch);
  CLI11_PARSE(app, argc, argv);
  auto stub = vigil::v1::WorkerService::NewStub(grpc::CreateChannel(server, grpc::InsecureChannelCredentials()));
  grpc::ClientContext rc;
  vigil::v1::RegisterWorkerRequest reg;
  reg.set_name("queue_bench");
  vigil::v1::RegisterWorkerResponse worker;
  if (!stub->RegisterWorker(&rc, reg, &worker).ok()) return 1;
  const std::string line =
      "cumberland,6,3,pso,4,true,open,0,1,30.5,120,true,0,450,570,searcher,200,300,2000,sebs,0.1,100,1,true,1,2.5,"
      "0.7,1,2,-30,2,0.01,5,2,5,-90,-20,0.5,400,600,250,0.4,20,2400000000,4,1;2;3";
  const auto t0 = std::chrono::steady_clock::now();
  long long trials = 0;
  for (;;) {
    grpc::ClientContext cc;
    vigil::v1::ClaimTrialsRequest claim;
    claim.set_worker_id(worker.worker_id());
    claim.set_max_trials(batch);
    vigil::v1::ClaimTrialsResponse leases;
    if (!stub->ClaimTrials(&cc, claim, &leases).ok()) return 1;
    if (leases.leases_size() == 0) break;
    // vigild stores a result only when it names vigild's hash of the map,
    // also as the CSV line's last field.
    const std::string sha = leases.map_sha256().count("cumberland") ? leases.map_sha256().at("cumberland") : "";
    const std::string line_with_sha = line + "," + sha;
    vigil::v1::ReportResultsRequest report;
    report.set_worker_id(worker.worker_id());
    for (const auto& l : leases.leases()) {
      auto* r = report.add_results();
      r->set_sweep_id(l.sweep_id());
      r->set_index(l.index());
      r->set_csv_line(line_with_sha);
      r->set_map_sha256(sha);
      r->set_map("cumberland");
      r->set_n(6);
      r->set_k(3);
      r->set_algorithm("pso");
      r->set_comm_range("4");
      r->set_pm(true);
      r->set_source("open");
      r->set_idleness(30.5);
      r->set_ttf(120);
      r->set_found(true);
    }
    grpc::ClientContext pc;
    vigil::v1::ReportResultsResponse stored;
    if (!stub->ReportResults(&pc, report, &stored).ok()) return 1;
    trials += stored.stored();
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%lld trials claimed and reported through vigild in %.2f s: %.0f trials/s (batch %d)\n", trials, s,
              trials / s, batch);
  (void)sweep;
  return 0;
}
