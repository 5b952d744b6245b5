// WorkerService: what vigil-worker processes call, in one protocol
// (v1::WORKER_PROTOCOL_RANGES; a worker that speaks another is refused at
// RegisterWorker, told the version this vigild needs). A claim hands out
// ranges of trial indices with the plan of each sweep they belong to (the
// stored spec and its maps' source names, once per worker and sweep), from
// which the worker decodes every trial's parameters as vigild does. With
// them comes the content hash of each map they run on, so a worker needs
// nothing but the server: a map it lacks it fetches
// (MapService.GetMapBundle), and a result is stored only if it ran on
// vigild's own copy of the map.
//
// A result is the trial's outcome as numbers. It is stored only when its
// trial was leased to the worker that sends it (ExperimentStore::Report)
// and its outcome is one the trial as planned can have (FindOutcomeFault,
// with the node count of vigild's copy of the map); vigild writes the
// trial's line and row itself, from the trial as its sweep planned it. A
// stored result is final, and every export and analysis reads it.
// docs/STORAGE.md says what a dishonest worker can still do.
//
// Registration is bounded (--max-workers, --forget-workers-ms); a worker
// that exits says so (ReleaseTrials' leaving), and one not heard from
// within kSilentHeartbeats heartbeat intervals is listed as not connected.
//
// A worker's environment errors come as ReleaseTrials with worker_error:
// the trials go back to the queue uncharged and the worker is charged
// (ExperimentStore::ReportWorkerError), which after a few in a row makes
// ClaimTrials give it nothing for a while, with the reason.
//
// Each call is a few steps, each a function below: ClaimTrials validates,
// claims (waiting for trials when asked to), then builds the ranges, plans
// and map hashes; ReportResults checks each result (its trial, map and
// outcome), writes the ones that pass, then charges the refusals and
// records the failures.
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>
#include <set>

#include "core/printable.h"
#include "core/trial_table.h"
#include "proto/trial_result_proto.h"
#include "server/services.h"

namespace vigil::server {
namespace {

constexpr std::size_t kMaxErrorText = 2000;
// A worker is connected while heard from within this many heartbeat
// intervals (a heartbeat late by one or two is not yet silence).
constexpr std::int64_t kSilentHeartbeats = 3;

// The map of trial `index` of `plan`: the block that holds it.
const std::string* MapOfTrial(const SweepPlan& plan, std::int64_t index) {
  if (index < 0) return nullptr;
  for (const SweepPlan::Block& b : plan.blocks()) {
    const auto i = static_cast<std::uint64_t>(index);
    if (i >= b.first && i < b.first + b.count) return &b.map;
  }
  return nullptr;
}

std::string Seconds(std::int64_t ms) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f s", static_cast<double>(ms) / 1000.0);
  return buf;
}

// A store error about the caller: an unknown worker is named as the
// request's worker_id field (NOT_FOUND tells a worker to register again).
grpc::Status WorkerError(const Status& s) {
  if (s.code() == Status::Code::kNotFound) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "worker_id: " + s.message());
  }
  return ToGrpc(s);
}

// ---------------------------------------------------------------- register

// The one protocol this vigild speaks; any other is FAILED_PRECONDITION,
// naming the version needed and the one sent (a worker built before
// versions sends none: 0).
grpc::Status CheckProtocol(const v1::RegisterWorkerRequest& req) {
  if (req.protocol_version() == v1::WORKER_PROTOCOL_RANGES) return grpc::Status::OK;
  return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                      "protocol_version: this vigild speaks worker protocol " +
                          std::to_string(static_cast<int>(v1::WORKER_PROTOCOL_RANGES)) +
                          " (ranges of trials, outcomes as numbers); the worker sent " +
                          std::to_string(static_cast<int>(req.protocol_version())) +
                          ": run a vigil-worker of this vigil's version");
}

grpc::Status ValidateRegistration(const v1::RegisterWorkerRequest& req) {
  if (req.name().size() > 200 || req.host().size() > 200) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name/host: at most 200 characters");
  }
  // Both are printed by `vigil workers` and shown by the page.
  if (const std::string c = FirstControl(req.name()); !c.empty()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name: must not contain control characters (" + c + ")");
  }
  if (const std::string c = FirstControl(req.host()); !c.empty()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "host: must not contain control characters (" + c + ")");
  }
  if (req.threads() < 0 || req.threads() > 4096) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "threads: must be between 0 and 4096");
  }
  return grpc::Status::OK;
}

// ---------------------------------------------------------------- claim

grpc::Status ValidateClaim(const v1::ClaimTrialsRequest& req) {
  if (req.max_trials() < 1 || req.max_trials() > 10000) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "max_trials: must be between 1 and 10000");
  }
  if (req.wait_ms() < 0) return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "wait_ms: must be >= 0");
  return grpc::Status::OK;
}

// The caller has gone: cancelled, or its deadline passed. A claim that
// waited for the store past its caller's deadline leases nothing, since
// its caller would never hear of the leases.
bool CallerGone(grpc::ServerContext* ctx) {
  return ctx != nullptr && (ctx->IsCancelled() || ctx->deadline() <= std::chrono::system_clock::now());
}

// Guided self-scheduling: a claim gets at most its worker's share of what
// is queued, by threads, among itself and the workers that hold leases (at
// least one trial per thread of its own). While much is queued that
// changes nothing; near a sweep's end the last trials go out in ever
// smaller claims, so that no worker sits idle while another still holds a
// full queue: with 500 ms of work queued per worker, the paper preset's two
// workers finished up to half a second apart.
int FairShare(ServerState& s, std::int64_t worker_id, int asked) {
  auto share = s.store().ShareOf(worker_id);
  if (!share.ok()) return asked;  // the claim itself says what is wrong
  const std::int64_t all = share->own_threads + share->other_threads;
  const std::int64_t fair = (share->queued * share->own_threads + all - 1) / all;
  return static_cast<int>(std::clamp<std::int64_t>(fair, std::min<std::int64_t>(asked, share->own_threads), asked));
}

// What one claim leased, when, and whether the worker is paused instead.
struct Claimed {
  Result<std::vector<Lease>> leases = std::vector<Lease>{};
  std::int64_t now = 0;  // when the latest claim ran
  WorkerHealth paused;
};

// When a claim that found nothing stops waiting for trials: after wait_ms
// (at most ClaimWaits::kMaxWaitMs), and 100 ms before its caller's
// deadline so that the answer still reaches it (without a deadline,
// deadline() is the largest time point: no bound).
std::chrono::steady_clock::time_point WaitEnd(grpc::ServerContext* ctx, int wait_ms) {
  auto wait = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::milliseconds(std::min(wait_ms, ClaimWaits::kMaxWaitMs)));
  if (ctx != nullptr) {
    const auto left = ctx->deadline() - std::chrono::system_clock::now() - std::chrono::milliseconds(100);
    if (left < wait) wait = std::chrono::duration_cast<std::chrono::steady_clock::duration>(left);
  }
  return std::chrono::steady_clock::now() + wait;
}

// Leases the worker's fair share of the queue. When nothing is queued and
// the request says wait_ms, waits for trials (a sweep stored, trials given
// back) and claims again, in slices so that a caller that went away is
// noticed. The claim's transaction also marks the worker seen (and finds
// it unknown: NOT_FOUND), so a claim is one commit, not two.
Claimed ClaimLeases(ServerState& s, grpc::ServerContext* ctx, const v1::ClaimTrialsRequest& req) {
  Claimed c;
  ClaimWaits& waits = s.claim_waits();
  std::uint64_t generation = 0;
  auto claim = [&] {
    generation = waits.Generation();  // before the claim: a Notify() after it is not missed
    c.now = ServerState::NowMs();
    c.leases = s.store().Claim(req.worker_id(), FairShare(s, req.worker_id(), req.max_trials()), s.options().lease_ms,
                               c.now, s.options().max_attempts, &c.paused, [ctx] { return CallerGone(ctx); });
    return c.leases.ok() && c.leases->empty() && c.paused.paused_until_ms <= c.now;  // nothing to give
  };
  if (!claim() || req.wait_ms() <= 0) return c;
  const auto until = WaitEnd(ctx, req.wait_ms());
  while (std::chrono::steady_clock::now() < until && !CallerGone(ctx)) {
    const auto slice = std::min(until, std::chrono::steady_clock::now() + std::chrono::milliseconds(200));
    const ClaimWaits::End end = waits.Wait(generation, slice);
    if (end == ClaimWaits::End::kRefused) break;
    if (end == ClaimWaits::End::kQueued && !claim()) break;
  }
  return c;
}

// A paused worker's answer: no trials, why, and when to ask again.
void SayPaused(const v1::ClaimTrialsRequest& req, const Claimed& c, v1::ClaimTrialsResponse* resp) {
  const std::int64_t left = c.paused.paused_until_ms - c.now;
  resp->set_retry_after_ms(left);
  resp->set_paused_reason("worker " + std::to_string(req.worker_id()) + " gets no trials for " + Seconds(left) +
                          ": " + std::to_string(c.paused.recent_errors) +
                          " error(s) of its own in a row, the last: " + c.paused.last_error);
}

// Each sweep of a claim: its plan and whether it records telemetry, read
// once per claim.
class ClaimedSweeps {
 public:
  struct Sweep {
    Result<std::shared_ptr<const SweepPlan>> plan = Status::NotFound("");
    bool record_telemetry = false;
  };
  explicit ClaimedSweeps(ServerState& s) : s_(s) {}
  const Sweep& Of(std::int64_t id) {
    auto it = sweeps_.find(id);
    if (it != sweeps_.end()) return it->second;
    Sweep c{s_.Plan(id), false};
    if (auto info = s_.store().GetSweep(id); info.ok()) c.record_telemetry = info->record_telemetry;
    return sweeps_.emplace(id, std::move(c)).first->second;
  }

 private:
  ServerState& s_;
  std::map<std::int64_t, Sweep> sweeps_;
};

// Sweep `id`'s plan as a worker needs it (its stored spec, its maps'
// source names, its size), added to the answer.
grpc::Status AddPlan(ServerState& s, std::int64_t id, const SweepPlan& plan, v1::ClaimTrialsResponse* resp) {
  auto info = s.store().GetSweep(id, SweepView::kWithSpec);
  if (!info.ok()) return WorkerError(info.status());
  v1::SweepPlanSource& source = (*resp->mutable_plans())[id];
  source.set_spec_json(info->spec_json);
  source.set_total(static_cast<std::int64_t>(plan.size()));
  for (const SweepMap& m : plan.spec().maps) {
    if (auto names = s.SourcesOf(m.map)) {
      auto& out = (*source.mutable_map_sources())[m.map];
      out.mutable_names()->Assign(names->begin(), names->end());
    }
  }
  return grpc::Status::OK;
}

// The leases as ranges: runs of consecutive indices of one sweep at one
// attempt and the same send_telemetry, each with the seed vigild plans for
// its first trial, and the plan of each sweep the worker lacks. A lease
// whose sweep has no plan fails (the trial's fault, one attempt).
grpc::Status AddRanges(ServerState& s, const v1::ClaimTrialsRequest& req, const Claimed& c, ClaimedSweeps& sweeps,
                       v1::ClaimTrialsResponse* resp) {
  const std::set<std::int64_t> planned(req.planned_sweeps().begin(), req.planned_sweeps().end());
  v1::TrialRange* run = nullptr;  // the range the next lease may extend
  for (const Lease& l : c.leases.value()) {
    const ClaimedSweeps::Sweep& sweep = sweeps.Of(l.sweep_id);
    if (!sweep.plan.ok()) {
      s.store().Fail(req.worker_id(), l.sweep_id, l.index, sweep.plan.status().message(), 1, c.now);
      run = nullptr;
      continue;
    }
    const bool telemetry = sweep.record_telemetry || s.hub().Watched({l.sweep_id, l.index});
    if (run != nullptr && run->sweep_id() == l.sweep_id && run->first() + run->count() == l.index &&
        run->attempt() == l.attempt && run->send_telemetry() == telemetry) {
      run->set_count(run->count() + 1);
      continue;
    }
    const SweepPlan& plan = *sweep.plan.value();
    run = resp->add_ranges();
    run->set_sweep_id(l.sweep_id);
    run->set_first(l.index);
    run->set_count(1);
    run->set_attempt(l.attempt);
    run->set_send_telemetry(telemetry);
    run->set_first_seed(plan.Trial(static_cast<std::uint64_t>(l.index)).params.seed);
    if (planned.count(l.sweep_id) == 0 && resp->plans().count(l.sweep_id) == 0) {
      if (grpc::Status p = AddPlan(s, l.sweep_id, plan, resp); !p.ok()) return p;
    }
  }
  return grpc::Status::OK;
}

// The hash of every map the ranges run on (the plan's blocks each
// overlaps), once per map per claim; ServerState hashes a map once per
// process. A map vigild cannot load is left out.
void AddMapHashes(ServerState& s, ClaimedSweeps& sweeps, v1::ClaimTrialsResponse* resp) {
  auto& hashes = *resp->mutable_map_sha256();
  for (const v1::TrialRange& r : resp->ranges()) {
    const auto first = static_cast<std::uint64_t>(r.first()), end = first + static_cast<std::uint64_t>(r.count());
    for (const SweepPlan::Block& b : sweeps.Of(r.sweep_id()).plan.value()->blocks()) {
      if (b.first >= end || first >= b.first + b.count || hashes.count(b.map) != 0) continue;
      if (std::string sha = s.MapSha256(b.map); !sha.empty()) hashes[b.map] = std::move(sha);
    }
  }
}

// ---------------------------------------------------------------- report

// What vigild makes of one reported result.
struct CheckedResult {
  enum class Verdict { kStore, kUnknown, kRefused } verdict = Verdict::kUnknown;
  TrialOutcome outcome;  // kStore
  std::string why;       // kRefused
};

// Checks reported results against their trials as planned. A result must
// be a trial's outcome as numbers (TrialResult.outcome), run on vigild's
// copy of its map (of a map vigild cannot load, the worker's hash is
// taken, if it looks like one), with values a trial of the planned
// parameters can have and one node_idleness value per node of the map
// (FindOutcomeFault): a stored result is final (the first one wins), so a
// bad one would break the sweep's results and export for good. A result
// for a trial no plan has is never stored. The map hashes and node counts
// are looked up once per map per call.
class ResultChecker {
 public:
  explicit ResultChecker(ServerState& s) : s_(s) {}

  CheckedResult Check(const v1::TrialResult& r) {
    CheckedResult c;
    auto plan = s_.Plan(r.sweep_id());
    const std::string* map = plan.ok() ? MapOfTrial(*plan.value(), r.index()) : nullptr;
    if (map == nullptr) return c;  // kUnknown
    c.verdict = CheckedResult::Verdict::kRefused;
    if (!r.has_outcome()) {
      c.why = "outcome: missing; this vigild stores a result only as its outcome in numbers (worker protocol " +
              std::to_string(static_cast<int>(v1::WORKER_PROTOCOL_RANGES)) + ")";
      return c;
    }
    const std::string& want = HashOf(*map);
    if (want.empty() && !HashShape(r.map_sha256())) {
      c.why = "map_sha256: not a sha256 in lowercase hex";
      return c;
    }
    if (!want.empty() && r.map_sha256() != want) {
      c.why = "ran on map " + *map + " with sha256 '" + r.map_sha256().substr(0, 64) + "', but vigild's copy is " + want;
      return c;
    }
    const SweepTrial t = plan.value()->Trial(static_cast<std::uint64_t>(r.index()));
    const TrialResult outcome = OutcomeOf(r.outcome());
    if (const std::optional<OutcomeFault> fault = FindOutcomeFault(outcome, t.params, NodesOf(*map))) {
      c.why = "outcome." + fault->field + ": " + fault->why;
      return c;
    }
    // vigild writes the line and the row from the trial as planned.
    c.verdict = CheckedResult::Verdict::kStore;
    c.outcome.sweep_id = r.sweep_id();
    c.outcome.index = r.index();
    c.outcome.row = MakeTrialRow(t.params, t.repeat, outcome);
    c.outcome.row.map_sha256 = want.empty() ? r.map_sha256() : want;
    c.outcome.csv_line = TrialCsvLine(t.index, t.params, t.repeat, outcome, c.outcome.row.map_sha256);
    return c;
  }

 private:
  // vigild's hash of `map` ("" when it cannot load it).
  const std::string& HashOf(const std::string& map) {
    auto it = hashes_.find(map);
    if (it == hashes_.end()) it = hashes_.emplace(map, s_.MapSha256(map)).first;
    return it->second;
  }
  // The node count of vigild's copy of `map`; -1 when it cannot load it
  // (then FindOutcomeFault bounds the count instead).
  int NodesOf(const std::string& map) {
    auto it = nodes_.find(map);
    if (it == nodes_.end()) {
      auto bundle = s_.Map(map);
      it = nodes_.emplace(map, bundle.ok() ? bundle.value()->graph().size() : -1).first;
    }
    return it->second;
  }
  // A hash vigild cannot check (it cannot load the map) is still bounded.
  static bool HashShape(const std::string& sha) {
    return sha.size() <= 64 && sha.find_first_not_of("0123456789abcdef") == std::string::npos;
  }

  ServerState& s_;
  std::map<std::string, std::string> hashes_;
  std::map<std::string, int> nodes_;
};

// The results refused in one call: how many, and the first, with its trial.
struct Refusals {
  int count = 0;
  std::string first;
  void Add(const v1::TrialResult& r, const std::string& why) {
    if (++count == 1) {
      first = "results: sweep " + std::to_string(r.sweep_id()) + " trial " + std::to_string(r.index()) + ": " + why;
    }
  }
};

// Writes the outcomes that passed in one transaction and counts what the
// store made of each in `resp`: stored, duplicate, or refused because the
// trial was never leased to this worker.
grpc::Status WriteOutcomes(ServerState& s, std::int64_t worker_id, const std::vector<TrialOutcome>& outcomes,
                           std::int64_t now, v1::ReportResultsResponse* resp) {
  if (outcomes.empty()) return grpc::Status::OK;
  auto statuses = s.store().Report(worker_id, outcomes, now);
  if (!statuses.ok()) return WorkerError(statuses.status());
  int stored = 0, duplicates = 0, not_holder = 0;
  for (std::size_t i = 0; i < statuses->size(); ++i) {
    const TrialOutcome& o = outcomes[i];
    switch (statuses.value()[i]) {
      case ReportStatus::kStored:
        ++stored;
        break;
      case ReportStatus::kDuplicate:
        ++duplicates;
        spdlog::info("duplicate result of sweep {} trial {} from worker {} ignored", o.sweep_id, o.index, worker_id);
        break;
      case ReportStatus::kUnknown:
        spdlog::warn("result for unknown trial {}/{} from worker {} ignored", o.sweep_id, o.index, worker_id);
        break;
      case ReportStatus::kNotHolder:
        // Not charged to the trial (nothing changed) nor to the worker:
        // a worker whose lease was released or failed may still send
        // one honestly. Logged once per call.
        if (++not_holder == 1) {
          spdlog::warn("worker {}: result for sweep {} trial {} refused: the trial was never leased to it", worker_id,
                       o.sweep_id, o.index);
        }
        break;
    }
  }
  resp->set_stored(stored);
  resp->set_duplicates(duplicates);
  resp->set_refused(resp->refused() + not_holder);
  s.metrics().CountStored(stored, now);
  s.activity().Stored(worker_id, stored, now);
  return grpc::Status::OK;
}

// Results refused by their check are not stored: their leases run out and
// the trials run again. They are counted against the worker, which ran
// them on a map it should not have or sent what no trial can have.
grpc::Status ChargeRefusals(ServerState& s, std::int64_t worker_id, const Refusals& refused, std::int64_t now,
                            v1::ReportResultsResponse* resp) {
  resp->set_refused(resp->refused() + refused.count);
  if (refused.count == 0) return grpc::Status::OK;
  const std::string what =
      refused.first + (refused.count > 1 ? " (and " + std::to_string(refused.count - 1) + " more); not stored"
                                         : "; not stored");
  spdlog::warn("worker {}: {}", worker_id, what);
  auto h = s.store().ReportWorkerError(worker_id, {}, what.substr(0, kMaxErrorText), s.options().worker_errors, now);
  if (!h.ok()) return WorkerError(h.status());
  return grpc::Status::OK;
}

// The trials' own errors: each goes back to the queue or fails for good
// (ExperimentStore::Fail).
grpc::Status RecordFailures(ServerState& s, const v1::ReportResultsRequest& req, std::int64_t now) {
  for (const v1::TrialFailure& f : req.failures()) {
    spdlog::warn("sweep {} trial {} failed on worker {}: {}", f.sweep_id(), f.index(), req.worker_id(), f.error());
    Status st = s.store().Fail(req.worker_id(), f.sweep_id(), f.index(), f.error().substr(0, 2000),
                               s.options().max_attempts, now);
    if (st.code() == Status::Code::kNotFound) {
      // NOT_FOUND means "unknown worker" to a worker; an unknown trial is
      // only logged.
      spdlog::warn("failure report for unknown trial {}/{} ignored", f.sweep_id(), f.index());
    } else if (!st.ok()) {
      return ToGrpc(st);
    }
  }
  if (req.failures_size() > 0) s.claim_waits().Notify();  // a failed trial may be queued again
  return grpc::Status::OK;
}

}  // namespace

grpc::Status WorkerServiceImpl::RegisterWorker(grpc::ServerContext* ctx, const v1::RegisterWorkerRequest* req,
                                               v1::RegisterWorkerResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (grpc::Status p = CheckProtocol(*req); !p.ok()) {
    spdlog::warn("RegisterWorker from {} refused: {}", ctx != nullptr ? ctx->peer() : "in-process", p.error_message());
    return p;
  }
  if (grpc::Status v = ValidateRegistration(*req); !v.ok()) return v;
  auto id = s_.store().RegisterWorker(req->name(), req->host(), req->threads(), ServerState::NowMs(),
                                      s_.options().workers);
  if (!id.ok()) {
    if (id.status().code() == Status::Code::kResourceExhausted) {
      spdlog::warn("worker {} on {} refused: {}", req->name(), req->host(), id.status().message());
    }
    return ToGrpc(id.status());
  }
  spdlog::info("worker {} registered: {} on {} ({} threads) from {}", id.value(), req->name(), req->host(),
               req->threads(), ctx != nullptr ? ctx->peer() : "in-process");
  resp->set_worker_id(id.value());
  resp->set_lease_ms(s_.options().lease_ms);
  resp->set_heartbeat_ms(s_.options().heartbeat_ms);
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::ClaimTrials(grpc::ServerContext* ctx, const v1::ClaimTrialsRequest* req,
                                            v1::ClaimTrialsResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (grpc::Status v = ValidateClaim(*req); !v.ok()) return v;
  const Claimed c = ClaimLeases(s_, ctx, *req);
  if (!c.leases.ok()) return WorkerError(c.leases.status());
  resp->set_lease_expires_unix_ms(c.now + s_.options().lease_ms);
  if (c.paused.paused_until_ms > c.now) {
    SayPaused(*req, c, resp);
    return grpc::Status::OK;
  }
  ClaimedSweeps sweeps(s_);
  if (grpc::Status r = AddRanges(s_, *req, c, sweeps, resp); !r.ok()) return r;
  AddMapHashes(s_, sweeps, resp);
  // Gone while the response was built (after the commit): give the leases
  // back at once rather than leave them to expire.
  if (CallerGone(ctx)) {
    (void)s_.store().Release(req->worker_id(), c.leases.value());
    s_.claim_waits().Notify();
    return grpc::Status(grpc::StatusCode::CANCELLED, "the caller gave up before the claim was answered; "
                                                     "its leases were given back");
  }
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::Heartbeat(grpc::ServerContext* ctx, const v1::HeartbeatRequest* req,
                                          v1::HeartbeatResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  const std::int64_t now = ServerState::NowMs();
  std::vector<Lease> held;
  for (const v1::TrialRef& r : req->held()) held.push_back({r.sweep_id(), r.index(), r.attempt()});
  auto lost = s_.store().Heartbeat(req->worker_id(), held, s_.options().lease_ms, now);  // marks it seen too
  if (!lost.ok()) return WorkerError(lost.status());
  std::map<std::int64_t, bool> stopped;  // sweep -> cancelled or gone; one read per sweep
  for (const Lease& l : lost.value()) {
    v1::TrialRef* r = resp->add_lost();
    r->set_sweep_id(l.sweep_id);
    r->set_index(l.index);
    r->set_attempt(l.attempt);
    auto [it, fresh] = stopped.try_emplace(l.sweep_id, false);
    if (fresh) {
      Result<SweepState> state = s_.store().StateOf(l.sweep_id);
      it->second = state.ok() ? state.value() == SweepState::kCancelled
                              : state.status().code() == Status::Code::kNotFound;
    }
    if (it->second) *resp->add_cancelled() = *r;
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
  ResultChecker checker(s_);
  std::vector<TrialOutcome> outcomes;
  outcomes.reserve(req->results_size());
  Refusals refused;
  int unknown = 0;  // results of trials no plan has: never stored, not charged
  for (const v1::TrialResult& r : req->results()) {
    CheckedResult c = checker.Check(r);
    if (c.verdict == CheckedResult::Verdict::kStore) {
      outcomes.push_back(std::move(c.outcome));
    } else if (c.verdict == CheckedResult::Verdict::kRefused) {
      refused.Add(r, c.why);
    } else if (++unknown == 1) {
      spdlog::warn("result for unknown trial {}/{} from worker {} ignored", r.sweep_id(), r.index(), req->worker_id());
    }
  }
  if (grpc::Status w = WriteOutcomes(s_, req->worker_id(), outcomes, now, resp); !w.ok()) return w;
  if (grpc::Status c = ChargeRefusals(s_, req->worker_id(), refused, now, resp); !c.ok()) return c;
  return RecordFailures(s_, *req, now);
}

grpc::Status WorkerServiceImpl::ReleaseTrials(grpc::ServerContext* ctx, const v1::ReleaseTrialsRequest* req,
                                              v1::ReleaseTrialsResponse*) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  std::vector<Lease> leases;
  for (const v1::TrialRef& r : req->trials()) leases.push_back({r.sweep_id(), r.index(), r.attempt()});
  if (req->worker_error().empty()) {
    const Status released = s_.store().Release(req->worker_id(), leases);
    if (released.ok()) s_.claim_waits().Notify();
    if (released.ok() && req->leaving()) {
      const Status left = s_.store().Leave(req->worker_id(), ServerState::NowMs());
      if (left.ok()) spdlog::info("worker {} left", req->worker_id());
      return WorkerError(left);
    }
    return WorkerError(released);
  }
  // The worker's own fault: the trials are given back uncharged, the
  // worker is charged.
  const std::int64_t now = ServerState::NowMs();
  auto h = s_.store().ReportWorkerError(req->worker_id(), leases, req->worker_error().substr(0, kMaxErrorText),
                                        s_.options().worker_errors, now);
  if (!h.ok()) return WorkerError(h.status());
  if (!leases.empty()) s_.claim_waits().Notify();
  spdlog::warn("worker {} gave back {} trial(s) for an error of its own ({} in a row{}): {}", req->worker_id(),
               leases.size(), h->recent_errors,
               h->paused_until_ms > now ? "; no trials for it for " + Seconds(h->paused_until_ms - now) : "",
               req->worker_error().substr(0, kMaxErrorText));
  return grpc::Status::OK;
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
  const std::int64_t now = ServerState::NowMs();
  auto workers = s_.store().ListWorkers(200, now - s_.options().workers.forget_after_ms);
  if (!workers.ok()) return ToGrpc(workers.status());
  for (const WorkerRecord& w : workers.value()) {
    v1::WorkerInfo* out = resp->add_workers();
    out->set_id(w.id);
    out->set_name(w.name);
    out->set_host(w.host);
    out->set_threads(w.threads);
    out->set_registered_unix_ms(w.registered_ms);
    out->set_last_heard_unix_ms(w.last_seen_ms);
    out->set_left(w.left_ms != 0);
    out->set_connected(w.left_ms == 0 && now - w.last_seen_ms <= kSilentHeartbeats * s_.options().heartbeat_ms);
    out->set_leased(w.leased);
    const WorkerActivity::Figures f = s_.activity().Of(w.id, now);
    out->set_done(f.done);
    out->set_trials_per_second(f.per_second);
    out->set_healthy(w.health.healthy());
    out->set_recent_errors(w.health.recent_errors);
    out->set_errors(w.health.errors);
    out->set_last_error(w.health.last_error);
    out->set_last_error_unix_ms(w.health.last_error_ms);
    out->set_paused_until_unix_ms(w.health.paused_until_ms > now ? w.health.paused_until_ms : 0);
  }
  return grpc::Status::OK;
}

}  // namespace vigil::server
