// WorkerService: what vigil-worker processes call. A claim hands out each
// trial's full parameters, decoded from its sweep's plan, so a worker needs
// nothing but the maps.
#include <spdlog/spdlog.h>

#include "core/trial_table.h"
#include "server/services.h"

namespace vigil::server {
namespace {

// A store error about the caller: an unknown worker is named as the
// request's worker_id field (NOT_FOUND tells a worker to register again).
grpc::Status WorkerError(const Status& s) {
  if (s.code() == Status::Code::kNotFound) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "worker_id: " + s.message());
  }
  return ToGrpc(s);
}

}  // namespace

grpc::Status WorkerServiceImpl::RegisterWorker(grpc::ServerContext* ctx, const v1::RegisterWorkerRequest* req,
                                               v1::RegisterWorkerResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (req->name().size() > 200 || req->host().size() > 200) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name/host: at most 200 characters");
  }
  if (req->threads() < 0 || req->threads() > 4096) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "threads: must be between 0 and 4096");
  }
  auto id = s_.store().RegisterWorker(req->name(), req->host(), req->threads(), ServerState::NowMs());
  if (!id.ok()) return ToGrpc(id.status());
  spdlog::info("worker {} registered: {} on {} ({} threads) from {}", id.value(), req->name(), req->host(),
               req->threads(), ctx->peer());
  resp->set_worker_id(id.value());
  resp->set_lease_ms(s_.options().lease_ms);
  resp->set_heartbeat_ms(s_.options().heartbeat_ms);
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::ClaimTrials(grpc::ServerContext* ctx, const v1::ClaimTrialsRequest* req,
                                            v1::ClaimTrialsResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (req->max_trials() < 1 || req->max_trials() > 10000) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "max_trials: must be between 1 and 10000");
  }
  const std::int64_t now = ServerState::NowMs();
  if (Status t = s_.store().TouchWorker(req->worker_id(), now); !t.ok()) return WorkerError(t);
  auto leases = s_.store().Claim(req->worker_id(), req->max_trials(), s_.options().lease_ms, now,
                                   s_.options().max_attempts);
  if (!leases.ok()) return ToGrpc(leases.status());
  resp->set_lease_expires_unix_ms(now + s_.options().lease_ms);
  for (const Lease& l : leases.value()) {
    auto plan = s_.Plan(l.sweep_id);
    if (!plan.ok()) {
      s_.store().Fail(req->worker_id(), l.sweep_id, l.index, plan.status().message(), 1, now);
      continue;
    }
    auto info = s_.store().GetSweep(l.sweep_id);
    const SweepTrial t = plan.value()->Trial(static_cast<std::uint64_t>(l.index));
    v1::TrialLease* out = resp->add_leases();
    out->set_sweep_id(l.sweep_id);
    out->set_index(l.index);
    out->set_attempt(l.attempt);
    out->set_params_json(ParamsJson(t.params, t.repeat));
    out->set_send_telemetry((info.ok() && info->record_telemetry) || s_.hub().Watched({l.sweep_id, l.index}));
  }
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::Heartbeat(grpc::ServerContext* ctx, const v1::HeartbeatRequest* req,
                                          v1::HeartbeatResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  const std::int64_t now = ServerState::NowMs();
  if (Status t = s_.store().TouchWorker(req->worker_id(), now); !t.ok()) return WorkerError(t);
  std::vector<Lease> held;
  for (const v1::TrialRef& r : req->held()) held.push_back({r.sweep_id(), r.index(), r.attempt()});
  auto lost = s_.store().Heartbeat(req->worker_id(), held, s_.options().lease_ms, now);
  if (!lost.ok()) return ToGrpc(lost.status());
  for (const Lease& l : lost.value()) {
    v1::TrialRef* r = resp->add_lost();
    r->set_sweep_id(l.sweep_id);
    r->set_index(l.index);
    r->set_attempt(l.attempt);
  }
  for (const v1::TrialRef& r : req->held()) {
    if (s_.hub().Watched({r.sweep_id(), r.index()})) *resp->add_watched() = r;
  }
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::ReportResults(grpc::ServerContext* ctx, const v1::ReportResultsRequest* req,
                                              v1::ReportResultsResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  const std::int64_t now = ServerState::NowMs();
  std::vector<TrialOutcome> outcomes;
  outcomes.reserve(req->results_size());
  for (const v1::TrialResult& r : req->results()) {
    TrialOutcome o;
    o.sweep_id = r.sweep_id();
    o.index = r.index();
    o.row.map = r.map();
    o.row.n = r.n();
    o.row.k = r.k();
    o.row.algorithm = r.algorithm();
    o.row.comm_range = r.comm_range();
    o.row.pm = r.pm();
    o.row.source = r.source();
    o.row.repeat = r.repeat();
    o.row.seed = r.seed();
    o.row.idleness = r.idleness();
    o.row.ttf = r.ttf();
    o.row.found = r.found();
    o.csv_line = r.csv_line() + "\n";
    outcomes.push_back(std::move(o));
  }
  if (!outcomes.empty()) {
    auto statuses = s_.store().Report(req->worker_id(), outcomes, now);
    if (!statuses.ok()) return WorkerError(statuses.status());
    int stored = 0, duplicates = 0;
    for (std::size_t i = 0; i < statuses->size(); ++i) {
      switch (statuses.value()[i]) {
        case ReportStatus::kStored:
          ++stored;
          break;
        case ReportStatus::kDuplicate:
          ++duplicates;
          spdlog::info("duplicate result of sweep {} trial {} from worker {} ignored", outcomes[i].sweep_id,
                       outcomes[i].index, req->worker_id());
          break;
        case ReportStatus::kUnknown:
          spdlog::warn("result for unknown trial {}/{} from worker {} ignored", outcomes[i].sweep_id,
                       outcomes[i].index, req->worker_id());
          break;
      }
    }
    resp->set_stored(stored);
    resp->set_duplicates(duplicates);
    s_.metrics().CountStored(stored, now);
    s_.activity().Stored(req->worker_id(), stored, now);
  }
  for (const v1::TrialFailure& f : req->failures()) {
    spdlog::warn("sweep {} trial {} failed on worker {}: {}", f.sweep_id(), f.index(), req->worker_id(), f.error());
    Status s = s_.store().Fail(req->worker_id(), f.sweep_id(), f.index(), f.error().substr(0, 2000),
                               s_.options().max_attempts, now);
    if (s.code() == Status::Code::kNotFound) {
      // NOT_FOUND means "unknown worker" to a worker; an unknown trial is
      // only logged.
      spdlog::warn("failure report for unknown trial {}/{} ignored", f.sweep_id(), f.index());
    } else if (!s.ok()) {
      return ToGrpc(s);
    }
  }
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::ReleaseTrials(grpc::ServerContext* ctx, const v1::ReleaseTrialsRequest* req,
                                              v1::ReleaseTrialsResponse*) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  std::vector<Lease> leases;
  for (const v1::TrialRef& r : req->trials()) leases.push_back({r.sweep_id(), r.index(), r.attempt()});
  return WorkerError(s_.store().Release(req->worker_id(), leases));
}

grpc::Status WorkerServiceImpl::SendTelemetry(grpc::ServerContext* ctx, grpc::ServerReader<v1::TelemetryFrame>* in,
                                              v1::SendTelemetryResponse*) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  v1::TelemetryFrame frame;
  while (in->Read(&frame)) s_.hub().Publish(frame);
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::ListWorkers(grpc::ServerContext* ctx, const v1::ListWorkersRequest*,
                                            v1::ListWorkersResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  auto workers = s_.store().ListWorkers(200);
  if (!workers.ok()) return ToGrpc(workers.status());
  const std::int64_t now = ServerState::NowMs();
  for (const WorkerRecord& w : workers.value()) {
    v1::WorkerInfo* out = resp->add_workers();
    out->set_id(w.id);
    out->set_name(w.name);
    out->set_host(w.host);
    out->set_threads(w.threads);
    out->set_registered_unix_ms(w.registered_ms);
    out->set_last_heard_unix_ms(w.last_seen_ms);
    out->set_connected(now - w.last_seen_ms <= s_.options().lease_ms);
    out->set_leased(w.leased);
    const WorkerActivity::Figures f = s_.activity().Of(w.id, now);
    out->set_done(f.done);
    out->set_trials_per_second(f.per_second);
  }
  return grpc::Status::OK;
}

}  // namespace vigil::server
