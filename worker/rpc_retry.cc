// Worker's calls to vigild: every unary call goes through Call, which gives
// it a fresh deadline, retries it with capped, jittered exponential backoff
// while vigild is unreachable (forever, unless the caller gives up; at once
// when the channel is connected again, WaitToRetry), and
// registers the worker again when vigild no longer knows it (NOT_FOUND).
// Registration, releases and map fetches are here too; the claim, report
// and heartbeat loops that use Call are in worker.cc and result_outbox.cc.
#include <spdlog/spdlog.h>

#include "proto/rpc_credentials.h"
#include "worker/rpc_retry.h"
#include "worker/worker.h"

namespace vigil::worker {


grpc::Status Worker::Call(const char* what, const Rpc& rpc, const GiveUp& give_up, bool reregister,
                          std::chrono::milliseconds timeout) {
  Backoff backoff(opts_.backoff_initial, opts_.backoff_max);
  bool just_registered = false;
  for (int failures = 0;; ++failures) {
    const std::int64_t id = worker_id_.load();
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + (timeout.count() > 0 ? timeout : opts_.rpc_timeout));
    if (!opts_.token.empty()) ctx.AddMetadata("authorization", BearerValue(opts_.token));
    const grpc::Status s = rpc(ctx, id);
    if (s.ok()) {
      if (failures > 0) {
        spdlog::info("{}: succeeded after {} failed attempt(s)", what, failures);
        std::lock_guard lock(mu_);
        ++server_back_;  // the server is back: the other threads retry now
        WakeAll();
      }
      return s;
    }
    const bool unknown_worker = reregister && s.error_code() == grpc::StatusCode::NOT_FOUND;
    // NOT_FOUND right after registering again is about something else.
    if (unknown_worker && just_registered) return s;
    if (!Retryable(s) && !unknown_worker) return s;
    if (unknown_worker) {
      const grpc::Status r = Reregister(id, give_up);
      if (!r.ok()) return r;
      just_registered = true;
      continue;
    }
    just_registered = false;
    const auto delay = backoff.Next();
    if (failures == 0) {
      spdlog::warn("{}: {}; retrying in {} ms", what, Describe(s), delay.count());
    } else {
      spdlog::debug("{}: {}; retrying in {} ms", what, Describe(s), delay.count());
    }
    if (!WaitToRetry(delay, give_up)) return s;
  }
}

bool Worker::WaitToRetry(std::chrono::milliseconds delay, const GiveUp& give_up) {
  constexpr std::chrono::milliseconds kSlice{50};
  const auto until = std::chrono::steady_clock::now() + delay;
  std::int64_t back = 0;
  {
    std::lock_guard lock(mu_);
    ++stats_.retried;
    back = server_back_;
  }
  // A call that failed on a connected channel (a deadline, a cancel) waits
  // out its delay; one that found vigild gone retries once it is back.
  grpc_connectivity_state state = channel_->GetState(/*try_to_connect=*/false);
  bool lost = state != GRPC_CHANNEL_READY;
  for (;;) {
    {
      std::lock_guard lock(mu_);
      if (give_up()) return false;
      if (server_back_ != back) return true;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now >= until || (lost && state == GRPC_CHANNEL_READY)) return true;
    // Waiting on the channel's state, not sleeping: the wait also polls
    // the channel, so that its name lookups and connection attempts go on
    // while no call is in flight (else gRPC's c-ares resolver sees its
    // answer only at its backup poll, a second later).
    const auto slice = std::min<std::chrono::steady_clock::duration>(until - now, kSlice);
    channel_->WaitForStateChange(state, std::chrono::system_clock::now() + slice);
    // try_to_connect: an IDLE channel (gRPC's after its backoff) connects.
    state = channel_->GetState(/*try_to_connect=*/true);
    lost = lost || state != GRPC_CHANNEL_READY;
  }
}

grpc::Status Worker::Register(const GiveUp& give_up) {
  v1::RegisterWorkerRequest req;
  req.set_name(opts_.name);
  req.set_host(opts_.host);
  req.set_threads(opts_.threads);
  req.set_protocol_version(v1::WORKER_PROTOCOL_RANGES);
  v1::RegisterWorkerResponse resp;
  const grpc::Status s = Call(
      "RegisterWorker", [&](grpc::ClientContext& ctx, std::int64_t) { return stub_->RegisterWorker(&ctx, req, &resp); },
      give_up,
      /*reregister=*/false);
  if (!s.ok()) return s;
  const std::int64_t heartbeat_ms = resp.heartbeat_ms() > 0 ? resp.heartbeat_ms()
                                    : resp.lease_ms() > 0   ? std::max<std::int64_t>(1, resp.lease_ms() / 3)
                                                            : 1000;
  heartbeat_ms_ = heartbeat_ms;
  worker_id_ = resp.worker_id();
  spdlog::info("registered with {} as worker {} ({}, {} threads; lease {} ms, heartbeat {} ms)", opts_.server,
               resp.worker_id(), opts_.name, opts_.threads, resp.lease_ms(), heartbeat_ms);
  return s;
}

grpc::Status Worker::Reregister(std::int64_t stale_id, const GiveUp& give_up) {
  std::lock_guard reg(reg_mu_);
  if (worker_id_ != stale_id) return grpc::Status::OK;  // another thread already did
  spdlog::warn("the server does not know worker {}; registering again", stale_id);
  return Register(give_up);
}

void Worker::Release(std::vector<v1::TrialRef> refs, const GiveUp& give_up, const std::string& worker_error) {
  if (refs.empty()) return;
  v1::ReleaseTrialsRequest req;
  for (v1::TrialRef& r : refs) *req.add_trials() = std::move(r);
  req.set_worker_error(worker_error);
  const grpc::Status s = Call(
      "ReleaseTrials",
      [&](grpc::ClientContext& ctx, std::int64_t id) {
        req.set_worker_id(id);
        v1::ReleaseTrialsResponse resp;
        return stub_->ReleaseTrials(&ctx, req, &resp);
      },
      give_up);
  if (s.ok()) {
    if (worker_error.empty()) {
      spdlog::info("released {} trial(s) unrun", req.trials_size());
    } else {
      spdlog::warn("gave back {} trial(s) for an error of this worker: {}", req.trials_size(), worker_error);
    }
    std::lock_guard lock(mu_);
    stats_.released += req.trials_size();
  } else {
    spdlog::warn("could not release {} trial(s) ({}); their leases will expire", req.trials_size(), Describe(s));
  }
}

Result<MapFileSet> Worker::FetchMap(const std::string& name, std::string* sha256) {
  v1::GetMapBundleRequest req;
  req.set_name(name);
  v1::GetMapBundleResponse resp;
  // A few tries while the server is unreachable, not for ever: the trial
  // waits meanwhile, and an unreachable server is this worker's problem.
  int tries = 0;
  const grpc::Status s = Call(
      "GetMapBundle", [&](grpc::ClientContext& ctx, std::int64_t) { return map_stub_->GetMapBundle(&ctx, req, &resp); },
      [this, &tries] { return stop_ || ++tries >= 5; }, /*reregister=*/false, opts_.map_timeout);
  if (!s.ok()) {
    switch (s.error_code()) {
      case grpc::StatusCode::NOT_FOUND:            // vigild has no such map
      case grpc::StatusCode::FAILED_PRECONDITION:  // it has one that does not load
      case grpc::StatusCode::UNIMPLEMENTED:        // a vigild that serves no maps
        return Status::NotFound(Describe(s));
      case grpc::StatusCode::RESOURCE_EXHAUSTED:
        return Status::IoError(Describe(s) + " (the map is larger than this worker accepts, --max-map-bytes " +
                               std::to_string(opts_.max_map_bytes) + ")");
      default:
        return Status::IoError(Describe(s));
    }
  }
  MapFileSet set;
  set.map = resp.name();
  if (set.map != name) return Status::IoError("vigild sent map '" + set.map.substr(0, 64) + "' for '" + name + "'");
  std::set<std::string> seen;
  for (v1::MapFile& f : *resp.mutable_files()) {
    MapFile* into = f.role() == "scenario" ? &set.scenario.emplace()
                    : f.role() == "yaml"   ? &set.yaml
                    : f.role() == "image"  ? &set.image
                    : f.role() == "graph"  ? &set.graph
                                           : nullptr;
    if (into == nullptr || !seen.insert(f.role()).second) {
      return Status::IoError("vigild sent map " + name + " with a file of role '" + f.role().substr(0, 32) + "'" +
                             (into ? " twice" : ""));
    }
    into->name = f.name();
    into->bytes = std::move(*f.mutable_content());
  }
  for (const char* role : {"yaml", "image", "graph"}) {
    if (!seen.count(role)) return Status::IoError("vigild sent map " + name + " without its " + role + " file");
  }
  *sha256 = resp.sha256();
  return set;
}

// ---------------------------------------------------------------- threads

}  // namespace vigil::worker
