// TrialService: one trial — its state, and its live telemetry. Watching a
// trial is what makes its worker send frames (the worker learns it from
// its next heartbeat, or from the lease when the trial starts later).
#include "server/services.h"
#include "server/trial_replay.h"
#include "proto/trial_result_proto.h"

namespace vigil::server {
namespace {

// The (sweep_id, index) of a request: refused when not ids at all, NOT_FOUND
// naming the field when there is no such sweep or trial. OK when both exist.
grpc::Status CheckTrial(ServerState& s, std::int64_t sweep_id, std::int64_t index) {
  if (sweep_id < 1) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "sweep_id: must be a sweep id (an integer >= 1), got " + std::to_string(sweep_id));
  }
  if (index < 0) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        "index: must be a trial index (an integer >= 0), got " + std::to_string(index));
  }
  auto info = s.store().GetSweep(sweep_id);
  if (!info.ok()) {
    if (info.status().code() != Status::Code::kNotFound) return ToGrpc(info.status());
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "sweep_id: no sweep " + std::to_string(sweep_id));
  }
  if (index >= info->total) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "index: sweep " + std::to_string(sweep_id) + " has trials 0.." +
                                                         std::to_string(info->total - 1));
  }
  return grpc::Status::OK;
}

}  // namespace

grpc::Status TrialServiceImpl::GetTrial(grpc::ServerContext* ctx, const v1::GetTrialRequest* req,
                                        v1::GetTrialResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (grpc::Status c = CheckTrial(s_, req->sweep_id(), req->index()); !c.ok()) return c;
  auto plan = s_.Plan(req->sweep_id());
  if (!plan.ok()) return ToGrpc(plan.status());
  if (req->index() < 0 || static_cast<std::uint64_t>(req->index()) >= plan.value()->size()) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "index: sweep " + std::to_string(req->sweep_id()) + " has trials 0.." +
                                                         std::to_string(plan.value()->size() - 1));
  }
  auto t = s_.store().GetTrial(req->sweep_id(), req->index());
  if (!t.ok()) return ToGrpc(t.status());
  switch (t->state) {
    case TrialPhase::kQueued:
      resp->set_state(v1::TRIAL_STATE_QUEUED);
      break;
    case TrialPhase::kLeased:
      resp->set_state(v1::TRIAL_STATE_LEASED);
      break;
    case TrialPhase::kDone:
      resp->set_state(v1::TRIAL_STATE_DONE);
      break;
    case TrialPhase::kFailed:
      resp->set_state(v1::TRIAL_STATE_FAILED);
      break;
  }
  resp->set_params_json(ParamsJson(plan.value()->Trial(static_cast<std::uint64_t>(req->index())).params));
  resp->set_worker(t->worker_id ? std::to_string(t->worker_id) : "");
  resp->set_attempts(t->attempts);
  resp->set_last_error(t->last_error);
  if (t->row) FillTrialResult(req->sweep_id(), req->index(), *t->row, t->csv_line, resp->mutable_result());
  return grpc::Status::OK;
}

grpc::Status FollowTrial(ServerState& s, std::int64_t sweep_id, std::int64_t index,
                         const std::function<bool(const v1::TelemetryFrame&)>& write, const ClientGone& gone) {
  if (grpc::Status c = CheckTrial(s, sweep_id, index); !c.ok()) return c;
  auto t = s.store().GetTrial(sweep_id, index);
  if (!t.ok()) return ToGrpc(t.status());
  if (t->state == TrialPhase::kDone || t->state == TrialPhase::kFailed) {
    return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                        "index: trial " + std::to_string(index) + " has finished; its telemetry is only live "
                        "(run it with `vigil sim --telemetry` to see every step)");
  }
  const TelemetryHub::Key key{sweep_id, index};
  auto sub = s.hub().Subscribe(key);
  auto end = [&](grpc::Status st) {
    s.hub().Unsubscribe(key, sub);
    return st;
  };
  const grpc::Status cancelled(grpc::StatusCode::FAILED_PRECONDITION,
                               "id: sweep " + std::to_string(sweep_id) + " was cancelled; trial " +
                                   std::to_string(index) + " will not run");
  for (;;) {
    std::deque<v1::TelemetryFrame> batch;
    bool closed = false, overflowed = false, sweep_cancelled = false;
    {
      std::unique_lock lock(sub->mu);
      // Woken by a frame, the last one, an overflow or a cancel; else every
      // 500 ms, to see whether the client is still there.
      sub->cv.wait_for(lock, std::chrono::milliseconds(500), [&] {
        return !sub->frames.empty() || sub->closed || sub->overflowed || sub->cancelled;
      });
      batch.swap(sub->frames);
      sub->bytes = 0;
      closed = sub->closed;
      overflowed = sub->overflowed;
      sweep_cancelled = sub->cancelled;
    }
    for (const auto& f : batch) {
      if (!write(f)) return end(grpc::Status::OK);
    }
    if (overflowed) {
      return end(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                              "watch: this watcher fell more than " + std::to_string(s.hub().budget()) +
                                  " bytes of frames behind (--watch-buffer-bytes) and frames were lost; watch "
                                  "again to follow the trial from now"));
    }
    if (closed && batch.empty()) break;
    if (closed) continue;  // drain, then stop
    if (sweep_cancelled) return end(cancelled);
    if (gone()) return end(grpc::Status::OK);
    // The trial may end on a worker that never sent frames (it finished
    // before it heard of the watch).
    auto now = s.store().GetTrial(sweep_id, index);
    if (now.ok() && (now->state == TrialPhase::kDone || now->state == TrialPhase::kFailed)) {
      std::lock_guard lock(sub->mu);
      if (sub->frames.empty()) break;
    }
    // A queued trial of a sweep cancelled before this watch began (the
    // cancel woke only the watchers there were) will never run: say so
    // rather than wait for ever.
    if (now.ok() && now->state == TrialPhase::kQueued) {
      auto sweep = s.store().GetSweep(sweep_id);
      if (sweep.ok() && sweep->state == SweepState::kCancelled) return end(cancelled);
    }
  }
  return end(grpc::Status::OK);
}

grpc::Status TrialServiceImpl::WatchTrial(grpc::ServerContext* ctx, const v1::WatchTrialRequest* req,
                                          grpc::ServerWriter<v1::TelemetryFrame>* out) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  ServerState::StreamSlot slot(s_, Api::kGrpc);
  if (!slot.held()) return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, slot.Refusal());
  return FollowTrial(
      s_, req->sweep_id(), req->index(),
      [&](const v1::TelemetryFrame& f) { return !ctx->IsCancelled() && out->Write(f); },
      [ctx] { return ctx->IsCancelled(); });
}

grpc::Status TrialServiceImpl::ReplayTrial(grpc::ServerContext* ctx, const v1::ReplayTrialRequest* req,
                                           grpc::ServerWriter<v1::ReplayEvent>* out) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (grpc::Status c = CheckTrial(s_, req->sweep_id(), req->index()); !c.ok()) return c;
  v1::ReplayEvent event;
  v1::ReplayOutcome outcome;
  grpc::Status st = server::ReplayTrial(
      s_, req->sweep_id(), req->index(),
      [&](const v1::TelemetryFrame& f) {
        *event.mutable_frame() = f;
        return !ctx->IsCancelled() && out->Write(event);
      },
      &outcome, {}, nullptr, nullptr, [ctx] { return ctx != nullptr && ctx->IsCancelled(); });
  if (!st.ok() || ctx->IsCancelled()) return st;
  *event.mutable_outcome() = outcome;
  out->Write(event);
  return grpc::Status::OK;
}

}  // namespace vigil::server
