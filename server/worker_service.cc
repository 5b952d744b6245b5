// WorkerService: what vigil-worker processes call. A claim hands out
// ranges of trial indices with the plan of each sweep they belong to (the
// stored spec and its maps' source names, once per worker and sweep), from
// which the worker decodes every trial's parameters as vigild does; to a
// worker that does not take ranges, each trial's parameters. With them
// comes the content hash of each map they run on, so a worker needs
// nothing but the server:
// a map it lacks it fetches (MapService.GetMapBundle), and a result is
// stored only if it ran on vigild's own copy of the map.
//
// A result is stored only when its trial was leased to the worker that
// sends it (ExperimentStore::Report) and its outcome is one the trial as
// planned can have (FindOutcomeFault, with the node count of vigild's copy
// of the map): a stored result is final, and every export and analysis
// reads it. docs/STORAGE.md says what a dishonest worker can still do.
//
// Registration is bounded (--max-workers, --forget-workers-ms); a worker
// that exits says so (ReleaseTrials' leaving), and one not heard from
// within kSilentHeartbeats heartbeat intervals is listed as not connected.
//
// A worker's environment errors come as ReleaseTrials with worker_error:
// the trials go back to the queue uncharged and the worker is charged
// (ExperimentStore::ReportWorkerError), which after a few in a row makes
// ClaimTrials give it nothing for a while, with the reason.
#include <spdlog/spdlog.h>

#include <chrono>
#include <map>
#include <set>

#include "core/map_file_set.h"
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
// A csv_line longer than this is refused unread: a trial line is a few
// hundred bytes plus about 10 per map node.
constexpr std::size_t kMaxCsvLine = 1 << 20;

// The map of trial `index` of `plan`: the block that holds it.
const std::string* MapOfTrial(const SweepPlan& plan, std::int64_t index) {
  if (index < 0) return nullptr;
  for (const SweepPlan::Block& b : plan.blocks()) {
    const auto i = static_cast<std::uint64_t>(index);
    if (i >= b.first && i < b.first + b.count) return &b.map;
  }
  return nullptr;
}

bool EndsWith(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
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

}  // namespace

// Guided self-scheduling: a claim gets at most its worker's share of what
// is queued, by threads, among itself and the workers that hold leases (at
// least one trial per thread of its own). While much is queued that
// changes nothing; near a sweep's end the last trials go out in ever
// smaller claims, so that no worker sits idle while another still holds a
// full queue: with 500 ms of work queued per worker, the paper preset's two
// workers finished up to half a second apart.
int WorkerServiceImpl::FairShare(std::int64_t worker_id, int asked) {
  auto share = s_.store().ShareOf(worker_id);
  if (!share.ok()) return asked;  // the claim itself says what is wrong
  const std::int64_t all = share->own_threads + share->other_threads;
  const std::int64_t fair = (share->queued * share->own_threads + all - 1) / all;
  return static_cast<int>(std::clamp<std::int64_t>(fair, std::min<std::int64_t>(asked, share->own_threads), asked));
}

grpc::Status WorkerServiceImpl::RegisterWorker(grpc::ServerContext* ctx, const v1::RegisterWorkerRequest* req,
                                               v1::RegisterWorkerResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (req->name().size() > 200 || req->host().size() > 200) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name/host: at most 200 characters");
  }
  // Both are printed by `vigil workers` and shown by the page.
  if (const std::string c = FirstControl(req->name()); !c.empty()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name: must not contain control characters (" + c + ")");
  }
  if (const std::string c = FirstControl(req->host()); !c.empty()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "host: must not contain control characters (" + c + ")");
  }
  if (req->threads() < 0 || req->threads() > 4096) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "threads: must be between 0 and 4096");
  }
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
  resp->set_accepts_outcomes(true);
  return grpc::Status::OK;
}

grpc::Status WorkerServiceImpl::ClaimTrials(grpc::ServerContext* ctx, const v1::ClaimTrialsRequest* req,
                                            v1::ClaimTrialsResponse* resp) {
  if (grpc::Status a = s_.Admit(ctx); !a.ok()) return a;
  if (req->max_trials() < 1 || req->max_trials() > 10000) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "max_trials: must be between 1 and 10000");
  }
  std::int64_t now = 0;  // when the latest claim ran
  WorkerHealth paused;
  // A claim that waited for the store past its caller's deadline leases
  // nothing: its caller will never hear of the leases (issue 12, item 10).
  auto gave_up = [ctx] {
    return ctx != nullptr && (ctx->IsCancelled() || ctx->deadline() <= std::chrono::system_clock::now());
  };
  if (req->wait_ms() < 0) return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "wait_ms: must be >= 0");
  // The claim's transaction also marks the worker seen (and finds it
  // unknown: NOT_FOUND), so a claim is one commit, not two.
  ClaimWaits& waits = s_.claim_waits();
  std::uint64_t generation = 0;
  Result<std::vector<Lease>> leases = std::vector<Lease>{};
  auto claim = [&] {
    generation = waits.Generation();  // before the claim: a Notify() after it is not missed
    now = ServerState::NowMs();
    leases = s_.store().Claim(req->worker_id(), FairShare(req->worker_id(), req->max_trials()),
                              s_.options().lease_ms, now, s_.options().max_attempts, &paused, gave_up);
    return leases.ok() && leases->empty() && paused.paused_until_ms <= now;  // nothing to give
  };
  if (claim() && req->wait_ms() > 0) {
    // Nothing queued: wait for trials, in slices so that a caller that went
    // away is noticed, and ending 100 ms before its deadline so that the
    // answer still reaches it (without a deadline, deadline() is the
    // largest time point: no bound).
    const auto start = std::chrono::steady_clock::now();
    auto wait = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::milliseconds(std::min(req->wait_ms(), ClaimWaits::kMaxWaitMs)));
    if (ctx != nullptr) {
      const auto left = ctx->deadline() - std::chrono::system_clock::now() - std::chrono::milliseconds(100);
      if (left < wait) wait = std::chrono::duration_cast<std::chrono::steady_clock::duration>(left);
    }
    const auto until = start + wait;
    while (std::chrono::steady_clock::now() < until && !gave_up()) {
      const auto slice = std::min(until, std::chrono::steady_clock::now() + std::chrono::milliseconds(200));
      const ClaimWaits::End end = waits.Wait(generation, slice);
      if (end == ClaimWaits::End::kRefused) break;
      if (end == ClaimWaits::End::kQueued && !claim()) break;
    }
  }
  if (!leases.ok()) return WorkerError(leases.status());
  resp->set_lease_expires_unix_ms(now + s_.options().lease_ms);
  if (paused.paused_until_ms > now) {
    resp->set_retry_after_ms(paused.paused_until_ms - now);
    resp->set_paused_reason("worker " + std::to_string(req->worker_id()) + " gets no trials for " +
                            Seconds(paused.paused_until_ms - now) + ": " + std::to_string(paused.recent_errors) +
                            " error(s) of its own in a row, the last: " + paused.last_error);
    return grpc::Status::OK;
  }
  auto& hashes = *resp->mutable_map_sha256();
  auto hash_map = [&](const std::string& map) {
    if (hashes.count(map) != 0) return;
    // Once per map per claim; ServerState hashes a map once per process.
    std::string sha = s_.MapSha256(map);
    if (!sha.empty()) hashes[map] = std::move(sha);
  };
  // Each sweep's plan and whether it records telemetry, read once per claim.
  struct SweepOfClaim {
    Result<std::shared_ptr<const SweepPlan>> plan = Status::NotFound("");
    bool record_telemetry = false;
  };
  std::map<std::int64_t, SweepOfClaim> sweeps;
  auto sweep_of = [&](std::int64_t id) -> const SweepOfClaim& {
    auto it = sweeps.find(id);
    if (it != sweeps.end()) return it->second;
    SweepOfClaim c{s_.Plan(id), false};
    if (auto info = s_.store().GetSweep(id); info.ok()) c.record_telemetry = info->record_telemetry;
    return sweeps.emplace(id, std::move(c)).first->second;
  };
  if (req->accepts_ranges()) {
    const std::set<std::int64_t> planned(req->planned_sweeps().begin(), req->planned_sweeps().end());
    v1::TrialRange* run = nullptr;  // the range the next lease may extend
    for (const Lease& l : leases.value()) {
      const SweepOfClaim& sweep = sweep_of(l.sweep_id);
      if (!sweep.plan.ok()) {
        s_.store().Fail(req->worker_id(), l.sweep_id, l.index, sweep.plan.status().message(), 1, now);
        run = nullptr;
        continue;
      }
      const bool telemetry = sweep.record_telemetry || s_.hub().Watched({l.sweep_id, l.index});
      if (run != nullptr && run->sweep_id() == l.sweep_id && run->first() + run->count() == l.index &&
          run->attempt() == l.attempt && run->send_telemetry() == telemetry) {
        run->set_count(run->count() + 1);
        continue;
      }
      run = resp->add_ranges();
      run->set_sweep_id(l.sweep_id);
      run->set_first(l.index);
      run->set_count(1);
      run->set_attempt(l.attempt);
      run->set_send_telemetry(telemetry);
      const SweepPlan& plan = *sweep.plan.value();
      run->set_first_seed(plan.Trial(static_cast<std::uint64_t>(l.index)).params.seed);
      if (planned.count(l.sweep_id) == 0 && resp->plans().count(l.sweep_id) == 0) {
        auto info = s_.store().GetSweep(l.sweep_id, SweepView::kWithSpec);
        if (!info.ok()) return WorkerError(info.status());
        v1::SweepPlanSource& source = (*resp->mutable_plans())[l.sweep_id];
        source.set_spec_json(info->spec_json);
        source.set_total(static_cast<std::int64_t>(plan.size()));
        for (const SweepMap& m : plan.spec().maps) {
          if (auto names = s_.SourcesOf(m.map)) {
            auto& out = (*source.mutable_map_sources())[m.map];
            out.mutable_names()->Assign(names->begin(), names->end());
          }
        }
      }
    }
    // The maps each range runs on: the plan's blocks it overlaps.
    for (const v1::TrialRange& r : resp->ranges()) {
      const auto first = static_cast<std::uint64_t>(r.first()), end = first + static_cast<std::uint64_t>(r.count());
      for (const SweepPlan::Block& b : sweeps.at(r.sweep_id()).plan.value()->blocks()) {
        if (b.first < end && first < b.first + b.count) hash_map(b.map);
      }
    }
  } else {
    for (const Lease& l : leases.value()) {
      const SweepOfClaim& sweep = sweep_of(l.sweep_id);
      if (!sweep.plan.ok()) {
        s_.store().Fail(req->worker_id(), l.sweep_id, l.index, sweep.plan.status().message(), 1, now);
        continue;
      }
      const SweepTrial t = sweep.plan.value()->Trial(static_cast<std::uint64_t>(l.index));
      v1::TrialLease* out = resp->add_leases();
      out->set_sweep_id(l.sweep_id);
      out->set_index(l.index);
      out->set_attempt(l.attempt);
      out->set_params_json(ParamsJson(t.params, t.repeat));
      hash_map(t.params.map);
      out->set_send_telemetry(sweep.record_telemetry || s_.hub().Watched({l.sweep_id, l.index}));
    }
  }
  // Gone while the response was built (after the commit): give the leases
  // back at once rather than leave them to expire.
  if (gave_up()) {
    (void)s_.store().Release(req->worker_id(), leases.value());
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
  std::vector<TrialOutcome> outcomes;
  outcomes.reserve(req->results_size());
  // A result must have run on vigild's copy of its map: the hash it names
  // and its CSV line's last field are both vigild's (of a map vigild cannot
  // load, the worker's hash is taken, if it looks like one). And its line
  // and fields must be those of the trial as planned, with outcomes such a
  // trial can have, one node_idleness value per node of the map
  // (FindOutcomeFault, CheckTrialCsvLine): a stored result is final (the
  // first one wins), so a bad one would break the sweep's results and
  // export for good. A result for a trial no plan has is never stored.
  std::map<std::string, std::string> expected;  // map -> hash, this call
  std::string refused;
  int refused_count = 0;
  auto refuse = [&](const v1::TrialResult& r, const std::string& why) {
    if (++refused_count == 1) {
      refused = "results: sweep " + std::to_string(r.sweep_id()) + " trial " + std::to_string(r.index()) + ": " + why;
    }
  };
  // vigild's hash of `map` ("" when it cannot load it), once per call.
  auto hash_of = [&](const std::string& map) -> const std::string& {
    auto it = expected.find(map);
    if (it == expected.end()) it = expected.emplace(map, s_.MapSha256(map)).first;
    return it->second;
  };
  auto refuse_copy = [&](const v1::TrialResult& r, const std::string& map, const std::string& want) {
    refuse(r, "ran on map " + map + " with sha256 '" + r.map_sha256().substr(0, 64) + "', but vigild's copy is " + want);
  };
  // The node count of vigild's copy of `map`; -1 when it cannot load it
  // (then FindOutcomeFault bounds the count instead).
  std::map<std::string, int> nodes_of_map;
  auto nodes_of = [&](const std::string& map) {
    auto it = nodes_of_map.find(map);
    if (it == nodes_of_map.end()) {
      auto bundle = s_.Map(map);
      it = nodes_of_map.emplace(map, bundle.ok() ? bundle.value()->graph().size() : -1).first;
    }
    return it->second;
  };
  // A hash vigild cannot check (it cannot load the map) is still bounded.
  auto hash_shape = [](const std::string& sha) {
    return sha.size() <= 64 && sha.find_first_not_of("0123456789abcdef") == std::string::npos;
  };
  int unknown = 0;  // results of trials no plan has: never stored
  for (const v1::TrialResult& r : req->results()) {
    // Every result is checked against its trial as planned; a trial that
    // has no plan (an unknown sweep or index) takes none.
    auto plan = s_.Plan(r.sweep_id());
    const std::string* map = plan.ok() ? MapOfTrial(*plan.value(), r.index()) : nullptr;
    if (map == nullptr) {
      if (++unknown == 1) {
        spdlog::warn("result for unknown trial {}/{} from worker {} ignored", r.sweep_id(), r.index(),
                     req->worker_id());
      }
      continue;
    }
    const std::string& want = hash_of(*map);
    if (want.empty() && !hash_shape(r.map_sha256())) {
      refuse(r, "map_sha256: not a sha256 in lowercase hex");
      continue;
    }
    if (r.has_outcome()) {
      // Numbers only: vigild writes the line and the row from the trial as
      // planned, once the numbers are ones such a trial can have.
      if (!want.empty() && r.map_sha256() != want) {
        refuse_copy(r, *map, want);
        continue;
      }
      const SweepTrial t = plan.value()->Trial(static_cast<std::uint64_t>(r.index()));
      const TrialResult outcome = OutcomeOf(r.outcome());
      if (const std::optional<OutcomeFault> fault = FindOutcomeFault(outcome, t.params, nodes_of(*map))) {
        refuse(r, "outcome." + fault->field + ": " + fault->why);
        continue;
      }
      TrialOutcome o;
      o.sweep_id = r.sweep_id();
      o.index = r.index();
      o.row = MakeTrialRow(t.params, t.repeat, outcome);
      o.row.map_sha256 = want.empty() ? r.map_sha256() : want;
      o.csv_line = TrialCsvLine(t.index, t.params, t.repeat, outcome, o.row.map_sha256);
      outcomes.push_back(std::move(o));
      continue;
    }
    // A line the worker wrote: exactly the one vigild writes for the trial.
    if (!want.empty() && (r.map_sha256() != want || !EndsWith(r.csv_line(), "," + want))) {
      refuse_copy(r, *map, want);
      continue;
    }
    if (r.csv_line().size() > kMaxCsvLine) {
      refuse(r, "csv_line: " + std::to_string(r.csv_line().size()) + " bytes, more than a trial line can be (" +
                    std::to_string(kMaxCsvLine) + ")");
      continue;
    }
    const SweepTrial t = plan.value()->Trial(static_cast<std::uint64_t>(r.index()));
    auto checked = CheckTrialCsvLine(r.csv_line(), t.index, t.params, t.repeat,
                                     want.empty() ? r.map_sha256() : want, nodes_of(*map));
    if (!checked.ok()) {
      refuse(r, checked.status().message());
      continue;
    }
    const TrialRow row = MakeTrialRow(t.params, t.repeat, checked.value());
    const char* field = r.map() != row.map                      ? "map"
                        : r.n() != row.n                        ? "n"
                        : r.k() != row.k                        ? "k"
                        : r.algorithm() != row.algorithm        ? "algorithm"
                        : r.comm_range() != row.comm_range      ? "comm_range"
                        : r.pm() != row.pm                      ? "pm"
                        : r.source() != row.source              ? "source"
                        : r.repeat() != row.repeat              ? "repeat"
                        : r.seed() != row.seed                  ? "seed"
                        : TrialCsvReal(r.idleness()) != TrialCsvReal(row.idleness) ? "idleness"
                        : r.ttf() != row.ttf                    ? "ttf"
                        : r.found() != row.found                ? "found"
                                                                : nullptr;
    if (field) {
      refuse(r, std::string(field) + ": differs from its csv_line");
      continue;
    }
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
    o.row.map_sha256 = r.map_sha256();
    o.csv_line = r.csv_line() + "\n";
    outcomes.push_back(std::move(o));
  }
  if (!outcomes.empty()) {
    auto statuses = s_.store().Report(req->worker_id(), outcomes, now);
    if (!statuses.ok()) return WorkerError(statuses.status());
    int stored = 0, duplicates = 0, not_holder = 0;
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
        case ReportStatus::kNotHolder:
          // Not charged to the trial (nothing changed) nor to the worker:
          // a worker whose lease was released or failed may still send
          // one honestly. Logged once per call.
          if (++not_holder == 1) {
            spdlog::warn("worker {}: result for sweep {} trial {} refused: the trial was never leased to it",
                         req->worker_id(), outcomes[i].sweep_id, outcomes[i].index);
          }
          break;
      }
    }
    resp->set_stored(stored);
    resp->set_duplicates(duplicates);
    resp->set_refused(resp->refused() + not_holder);
    s_.metrics().CountStored(stored, now);
    s_.activity().Stored(req->worker_id(), stored, now);
  }
  resp->set_refused(resp->refused() + refused_count);
  if (refused_count > 0) {
    // Not stored: their leases run out and the trials run again. Counted
    // against the worker, which ran them on a map it should not have.
    const std::string what = refused + (refused_count > 1 ? " (and " + std::to_string(refused_count - 1) +
                                                                 " more); not stored"
                                                           : "; not stored");
    spdlog::warn("worker {}: {}", req->worker_id(), what);
    auto h = s_.store().ReportWorkerError(req->worker_id(), {}, what.substr(0, kMaxErrorText),
                                          s_.options().worker_errors, now);
    if (!h.ok()) return WorkerError(h.status());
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
  if (req->failures_size() > 0) s_.claim_waits().Notify();  // a failed trial may be queued again
  return grpc::Status::OK;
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
