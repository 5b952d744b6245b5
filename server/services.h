// vigild's gRPC services (proto/vigil/v1/vigil.proto), each a thin layer
// that turns requests into ServerState / ExperimentStore calls and errors
// into gRPC status codes. Validation happens before anything is stored.
#pragma once

#include <functional>

#include "server/server_state.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil::server {

class SweepServiceImpl final : public v1::SweepService::Service {
 public:
  explicit SweepServiceImpl(ServerState& s) : s_(s) {}
  grpc::Status CreateSweep(grpc::ServerContext*, const v1::CreateSweepRequest*, v1::CreateSweepResponse*) override;
  grpc::Status GetSweep(grpc::ServerContext*, const v1::GetSweepRequest*, v1::GetSweepResponse*) override;
  grpc::Status ListSweeps(grpc::ServerContext*, const v1::ListSweepsRequest*, v1::ListSweepsResponse*) override;
  grpc::Status CancelSweep(grpc::ServerContext*, const v1::CancelSweepRequest*, v1::CancelSweepResponse*) override;
  grpc::Status WatchSweep(grpc::ServerContext*, const v1::WatchSweepRequest*,
                          grpc::ServerWriter<v1::SweepProgress>*) override;
  grpc::Status GetSweepResults(grpc::ServerContext*, const v1::GetSweepResultsRequest*,
                               v1::GetSweepResultsResponse*) override;
  grpc::Status StreamTrialResults(grpc::ServerContext*, const v1::StreamTrialResultsRequest*,
                                  grpc::ServerWriter<v1::TrialResult>*) override;

 private:
  ServerState& s_;
};

class WorkerServiceImpl final : public v1::WorkerService::Service {
 public:
  explicit WorkerServiceImpl(ServerState& s) : s_(s) {}
  grpc::Status RegisterWorker(grpc::ServerContext*, const v1::RegisterWorkerRequest*,
                              v1::RegisterWorkerResponse*) override;
  grpc::Status ClaimTrials(grpc::ServerContext*, const v1::ClaimTrialsRequest*, v1::ClaimTrialsResponse*) override;
  grpc::Status Heartbeat(grpc::ServerContext*, const v1::HeartbeatRequest*, v1::HeartbeatResponse*) override;
  grpc::Status ReportResults(grpc::ServerContext*, const v1::ReportResultsRequest*,
                             v1::ReportResultsResponse*) override;
  grpc::Status ReleaseTrials(grpc::ServerContext*, const v1::ReleaseTrialsRequest*,
                             v1::ReleaseTrialsResponse*) override;
  grpc::Status SendTelemetry(grpc::ServerContext*, grpc::ServerReader<v1::TelemetryFrame>*,
                             v1::SendTelemetryResponse*) override;
  grpc::Status ListWorkers(grpc::ServerContext*, const v1::ListWorkersRequest*, v1::ListWorkersResponse*) override;

 private:
  ServerState& s_;
};

class TrialServiceImpl final : public v1::TrialService::Service {
 public:
  explicit TrialServiceImpl(ServerState& s) : s_(s) {}
  grpc::Status GetTrial(grpc::ServerContext*, const v1::GetTrialRequest*, v1::GetTrialResponse*) override;
  grpc::Status WatchTrial(grpc::ServerContext*, const v1::WatchTrialRequest*,
                          grpc::ServerWriter<v1::TelemetryFrame>*) override;
  grpc::Status ReplayTrial(grpc::ServerContext*, const v1::ReplayTrialRequest*,
                           grpc::ServerWriter<v1::ReplayEvent>*) override;

 private:
  ServerState& s_;
};

// The streams behind WatchSweep and WatchTrial, for any transport: `write`
// gets each message and returns false once the client has gone; `gone`
// is asked at least every 500 ms while nothing is written (a watch of a
// trial that never runs writes nothing), and true ends the stream too.
// FollowSweep sends progress when it changes (and every 2 s regardless)
// until the sweep finishes; FollowTrial sends a trial's frames from now to
// its end, refuses a trial that has finished, and ends with
// FAILED_PRECONDITION when the sweep is cancelled, RESOURCE_EXHAUSTED
// when the watcher fell --watch-buffer-bytes behind.
using ClientGone = std::function<bool()>;
grpc::Status FollowSweep(ServerState& s, std::int64_t id, const std::function<bool(const v1::SweepProgress&)>& write,
                         const ClientGone& gone);
grpc::Status FollowTrial(ServerState& s, std::int64_t sweep_id, std::int64_t index,
                         const std::function<bool(const v1::TelemetryFrame&)>& write, const ClientGone& gone);

class MapServiceImpl final : public v1::MapService::Service {
 public:
  explicit MapServiceImpl(ServerState& s) : s_(s) {}
  grpc::Status ListMaps(grpc::ServerContext*, const v1::ListMapsRequest*, v1::ListMapsResponse*) override;
  grpc::Status GetMapBundle(grpc::ServerContext*, const v1::GetMapBundleRequest*, v1::GetMapBundleResponse*) override;

 private:
  ServerState& s_;
};

}  // namespace vigil::server
