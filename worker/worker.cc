// Worker design.
//
// Threads (all share one mutex, mu_; each kind waits on a condition
// variable of its own, see "Waking" below):
//   - Run()'s thread claims: whenever fewer than `threads` claimed trials
//     are waiting it asks for `batch` more, so the pool never runs dry and
//     the worker holds at most about batch + threads leases; with
//     queue_ahead, claims are sized to the worker's measured speed instead
//     (below);
//   - `threads` pool threads each take one trial from the queue at a time,
//     run it outside the lock (the WorldCache is shared: a map's world is
//     built once per process) and put the result in the outbox;
//   - the reporter sends the outbox when it holds report_every (500) entries
//     or its oldest entry has waited report_interval (200 ms);
//   - the heartbeat thread extends the leases of every trial held (queued,
//     running, or finished and not yet acknowledged), drops queued trials
//     whose lease was lost and records which trials are watched;
//   - a watched trial streams its frames from its own pool thread, over
//     its own SendTelemetry call (telemetry_stream.h).
// No thread holds mu_ during an RPC or a trial.
//
// Stopping: Stop() ends claiming at once; Shutdown() (on Run()'s thread)
// releases the queued leases, waits for the running trials, lets the
// reporter flush, and then ends the heartbeats — last, so that leases stay
// alive until their results are in.
//
// Why batch results: a trial takes a few milliseconds, so one report per
// trial would be hundreds of RPCs (and SQLite transactions, each with a
// sync) per second per worker; the server stores a batch in one
// transaction. 200 ms bounds how stale progress looks to a watcher, and
// 500 the size of a batch (about 300 kB). A paper trial takes 0.7 ms: with
// batches of 50 a worker thread would report 30 times a second, and each
// of those transactions would cost vigild more than the 50 rows in it.
//
// Why size claims by speed (queue_ahead, vigil-worker's default): with a
// fixed batch the claim for the next trials goes out when the last queued
// one starts, so a claim's round trip (a few ms through gRPC and a SQLite
// commit on a busy machine) must be shorter than one trial or the pool
// waits. Paper trials take about 0.7 ms: with batches of 4 the two workers
// of the paper preset stood idle a third of the time (efficiency 0.64). A
// queue of queue_ahead's worth of work, topped up when half is left, keeps
// the claim off the critical path and the claims few (each a transaction
// on vigild), while the work a worker holds when the sweep runs out, and
// the others may wait for, stays about queue_ahead.
//
// Waking: a pool thread changes the queue, the running set and the outbox
// once or twice per trial, so it wakes only a thread whose condition it may
// have made true: the claimer when the queue fell below low water, the
// reporter when the outbox became non-empty or full, Shutdown() once it is
// waiting. One condition variable notified by every change would wake
// every thread for each trial (the claimer, the reporter and the
// heartbeat: about six context switches a trial), which costs the paper
// preset's workers about 10% more CPU than the same trials in one process.
// The rare changes (stop, an error of our own, a claim's or a heartbeat's
// answer) WakeAll().
//
// The file is the worker's threads and its calls to vigild. What they share
// is in plain parts, each with its own contract and test: the LeaseBook
// (every trial held, from claim to acknowledgement), SweepPlans (a claim's
// ranges decoded by the sweeps' plans), the ResultOutbox (what waits to be
// reported, and when it is due), the ClaimSizer (how much to claim) and
// RpcRetry (how a call is retried).
//
// Failures: every RPC has a deadline and is retried with capped exponential
// backoff while the server is unreachable; results wait in the outbox
// meanwhile (their leases may expire, which is harmless: trials are
// deterministic and the server keeps the first result it gets).
//
// A worker's own errors (worker.h): the pool thread that meets one marks
// its trial and every queued trial faulty in the book — they would most
// likely meet it too — and the claim thread gives them back with the error,
// then waits out a capped exponential backoff before it claims again.
// Running trials (other threads, other maps) finish as usual.
#include "worker/worker.h"

#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

#include "core/trial.h"
#include "proto/api_json.h"
#include "proto/rpc_credentials.h"
#include "proto/trial_result_proto.h"
#include "worker/telemetry_stream.h"

namespace vigil::worker {

namespace {

v1::TrialRef ToRef(const Lease& l) {
  v1::TrialRef r;
  r.set_sweep_id(l.sweep_id);
  r.set_index(l.index);
  r.set_attempt(l.attempt);
  return r;
}

std::vector<Lease> ToLeases(const google::protobuf::RepeatedPtrField<v1::TrialRef>& refs) {
  std::vector<Lease> out;
  out.reserve(static_cast<std::size_t>(refs.size()));
  for (const v1::TrialRef& r : refs) out.push_back({r.sweep_id(), r.index(), r.attempt()});
  return out;
}

}  // namespace

struct Worker::Outcome {
  bool ok = false;
  bool worker_fault = false;  // not ok, and not the trial's fault: give it back (failure.error says why)
  bool stopped = false;       // not ok: its control stopped it (its sweep was cancelled, or Stop(now))
  v1::TrialResult result;
  v1::TrialFailure failure;
};

// How soon a channel finds vigild again once it lost it. gRPC's defaults
// suit a server that stays where it is: reconnects back off from 1 s to
// 120 s, and the server's name is looked up again at most every 30 s. A
// restarted container comes back within seconds at a new address under
// the same name, so both are shortened: reconnects start at
// backoff_initial and stay at most reconnect_max apart, each attempt has
// reconnect_max to connect, and a failed one may look the name up again
// after reconnect_max / 4. (A lookup is asked for only when connecting
// fails, so a reachable server costs no DNS traffic.)
void Worker::SetReconnectArgs(grpc::ChannelArguments& args) const {
  const auto ms = [](std::chrono::milliseconds d) { return static_cast<int>(std::max<std::int64_t>(d.count(), 1)); };
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, ms(opts_.backoff_initial));
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, ms(opts_.reconnect_max));  // the connect timeout, at least
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, ms(opts_.reconnect_max));
  args.SetInt(GRPC_ARG_DNS_MIN_TIME_BETWEEN_RESOLUTIONS_MS, ms(opts_.reconnect_max / 4));
}

Worker::Worker(WorkerOptions options)
    : opts_(std::move(options)),
      retry_(opts_.rpc_timeout, opts_.backoff_initial, opts_.backoff_max),
      maps_(opts_.map_path, opts_.cache_dir,
            [this](const std::string& name, std::string* sha256) { return FetchMap(name, sha256); }),
      // Bundles come from maps_, pinned to their hashes; never loaded by name.
      worlds_([](const std::string& m) -> Result<std::shared_ptr<const MapBundle>> {
        return Status::NotFound("map " + m + ": not loaded by name here");
      }),
      outbox_(opts_.report_every, opts_.report_interval),
      sizer_(opts_.threads, opts_.batch, opts_.queue_ahead) {
  grpc::ChannelArguments args;
  SetReconnectArgs(args);
  args.SetMaxReceiveMessageSize(64 << 20);  // a claim of 10,000 trials' parameters is over the 4 MB default
  channel_ = grpc::CreateCustomChannel(
      opts_.server, opts_.credentials ? opts_.credentials : grpc::InsecureChannelCredentials(), args);
  stub_ = v1::WorkerService::NewStub(channel_);
  // Maps on a channel of their own, whose message limit is the map limit:
  // gRPC refuses a larger map before it is in memory. (A distinct argument
  // keeps gRPC from sharing the other channel's connection and its limit.)
  // (Fresh arguments: a second SetMaxReceiveMessageSize on a copy would not
  // replace the first.)
  grpc::ChannelArguments map_args;
  SetReconnectArgs(map_args);
  map_args.SetMaxReceiveMessageSize(static_cast<int>(std::min<std::int64_t>(opts_.max_map_bytes + 4096, INT32_MAX)));
  map_args.SetString("vigil.channel", "maps");
  map_channel_ = grpc::CreateCustomChannel(
      opts_.server, opts_.credentials ? opts_.credentials : grpc::InsecureChannelCredentials(), map_args);
  map_stub_ = v1::MapService::NewStub(map_channel_);
}

Worker::~Worker() {
  Stop(/*now=*/true);
  for (std::thread& t : pool_) {
    if (t.joinable()) t.join();
  }
  if (reporter_.joinable()) reporter_.join();
  if (heartbeat_.joinable()) heartbeat_.join();
}

void Worker::Stop(bool now) {
  std::lock_guard lock(mu_);
  if (stop_ || now) {
    stop_now_ = true;  // a second Stop() means now
    book_.StopAll();
  }
  stop_ = true;
  WakeAll();
}

void Worker::WakeAll() {
  cv_.notify_all();
  claim_cv_.notify_all();
  work_cv_.notify_all();
  report_cv_.notify_all();
}

WorkerStats Worker::stats() const {
  std::lock_guard lock(mu_);
  return stats_;
}

bool Worker::busy() const {
  std::lock_guard lock(mu_);
  return book_.running() > 0;
}

std::vector<TrialProgress> Worker::running() const {
  std::lock_guard lock(mu_);
  return book_.Progress();
}

void Worker::Fatal(const std::string& message) {
  spdlog::error("{}", message);
  std::lock_guard lock(mu_);
  if (fatal_.ok()) fatal_ = Status::IoError(message);
  stop_ = stop_now_ = true;
  book_.StopAll();
  WakeAll();
}

Status Worker::Run() {
  {
    std::lock_guard lock(mu_);
    if (stop_) return Status::Ok();
  }
  grpc::Status s;
  {
    std::lock_guard reg(reg_mu_);
    s = Register([this] { return stop_; });
  }
  if (!s.ok()) {
    if (Retryable(s)) return Status::Ok();  // stopped while waiting for the server
    return Status::IoError("RegisterWorker (" + opts_.server + "): " + Describe(s));
  }
  for (int i = 0; i < opts_.threads; ++i) pool_.emplace_back([this] { PoolLoop(); });
  reporter_ = std::thread([this] { ReportLoop(); });
  heartbeat_ = std::thread([this] { HeartbeatLoop(); });
  ClaimLoop();
  Shutdown();
  std::lock_guard lock(mu_);
  spdlog::info("worker done: {} claimed, {} run, {} failed, {} stopped midway, {} dropped, {} released, "
               "{} reported, {} given back for errors of this worker",
               stats_.claimed, stats_.run, stats_.failed, stats_.stopped, stats_.dropped, stats_.released,
               stats_.reported, stats_.worker_errors);
  return fatal_;
}

void Worker::GiveBackAndBackOff(std::vector<Lease> leases, const std::string& error,
                                std::unique_lock<std::mutex>& lock) {
  // Wait before asking for more: the map may come back, memory free up.
  const int in_row = errors_in_row_;
  const auto delay = ErrorBackoff(in_row, opts_.error_backoff_initial, opts_.error_backoff_max);
  lock.unlock();
  Release(std::move(leases), [this] { return stop_now_; }, error);
  spdlog::warn("backing off {} ms after an error of this worker ({} in a row)", delay.count(), in_row);
  lock.lock();
  claim_cv_.wait_for(lock, delay, [this] { return stop_; });
}

void Worker::ClaimLoop() {
  for (;;) {
    int want = 0;
    v1::ClaimTrialsRequest req;
    {
      std::unique_lock lock(mu_);
      claim_cv_.wait(lock, [&] { return stop_ || book_.has_faulty() || book_.queued() < sizer_.LowWater(); });
      if (stop_) return;
      if (book_.has_faulty()) {
        // An error of our own: give the trials back with it.
        std::string error;
        std::vector<Lease> faulty = book_.TakeFaulty(&error);
        GiveBackAndBackOff(std::move(faulty), error, lock);
        continue;
      }
      want = sizer_.ClaimSize(book_.queued());
      if (opts_.max_trials > 0) {
        if (stats_.claimed >= opts_.max_trials) return;
        want = static_cast<int>(std::min<std::int64_t>(want, opts_.max_trials - stats_.claimed));
      }
      for (std::int64_t sweep : plans_.planned()) req.add_planned_sweeps(sweep);
    }
    req.set_max_trials(want);
    // With nothing queued vigild holds the claim until trials are (up to
    // idle_poll), so a new sweep starts here when it is stored; --once
    // wants to know at once.
    if (!opts_.once) req.set_wait_ms(static_cast<int>(std::min<std::int64_t>(opts_.idle_poll.count(), 5000)));
    const auto asked = std::chrono::steady_clock::now();
    v1::ClaimTrialsResponse resp;
    const grpc::Status s = Call(
        "ClaimTrials",
        [&](grpc::ClientContext& ctx, std::int64_t id) {
          req.set_worker_id(id);
          resp.Clear();
          return stub_->ClaimTrials(&ctx, req, &resp);
        },
        [this] { return stop_; });
    if (!s.ok()) {
      if (!Retryable(s)) Fatal("ClaimTrials: " + Describe(s));
      return;  // given up because we are stopping, or fatal
    }
    // New sweeps' plans, parsed before the lock is taken.
    const SweepPlans::Fresh fresh = SweepPlans::Parse(resp);
    std::unique_lock lock(mu_);
    for (const auto& [map, sha] : resp.map_sha256()) map_sha256_[map] = sha;
    const bool none = resp.ranges_size() == 0;
    if (none && !resp.paused_reason().empty()) {
      // vigild gives us nothing for a while because of our errors: wait it out.
      const auto wait = std::max(opts_.idle_poll, std::chrono::milliseconds(resp.retry_after_ms()));
      spdlog::warn("vigild: {} (asking again in {} ms)", resp.paused_reason(), wait.count());
      claim_cv_.wait_for(lock, wait, [this] { return stop_; });
      continue;
    }
    if (none) {
      if (opts_.once) {
        spdlog::info("no trials queued; finishing (--once)");
        return;
      }
      // Whatever of idle_poll the claim did not wait already (all of it,
      // from a vigild that answers at once).
      const auto rest = opts_.idle_poll - std::chrono::duration_cast<std::chrono::milliseconds>(
                                              std::chrono::steady_clock::now() - asked);
      spdlog::debug("no trials queued; asking again in {} ms", std::max<std::int64_t>(0, rest.count()));
      if (rest.count() > 0) claim_cv_.wait_for(lock, rest, [this] { return stop_; });
      continue;
    }
    SweepPlans::Decoded claim = plans_.Decode(resp, fresh);
    const int added = book_.Add(std::move(claim.trials));
    stats_.claimed += added;
    spdlog::debug("claimed {} trial(s)", added);
    WakeAll();
    if (!claim.unplannable.empty()) {
      // Not the trials' fault, and nothing this worker can run: given back
      // uncharged, as an error of its own.
      ++errors_in_row_;
      stats_.worker_errors += static_cast<std::int64_t>(claim.unplannable.size());
      GiveBackAndBackOff(std::move(claim.unplannable), claim.why, lock);
    }
  }
}

void Worker::Shutdown() {
  std::unique_lock lock(mu_);
  pool_exit_ = true;
  WakeAll();
  // Wait for the trials held to be done; once stopped, the ones not started
  // are given back instead (a Stop() may come at any point of this wait).
  for (bool said = false;;) {
    if (book_.has_faulty()) {
      std::string error;
      std::vector<Lease> faulty = book_.TakeFaulty(&error);
      lock.unlock();
      Release(std::move(faulty), [this] { return stop_now_; }, error);
      lock.lock();
      continue;
    }
    if (stop_ && book_.queued() > 0) {
      std::vector<Lease> unstarted = book_.TakeQueued();
      lock.unlock();
      Release(std::move(unstarted), [this] { return stop_now_; });
      lock.lock();
      continue;
    }
    if (stop_now_ || (book_.queued() == 0 && book_.running() == 0 && !book_.has_faulty())) break;
    if (stop_ && !said) {
      spdlog::info("waiting for {} running trial(s) to finish", book_.running());
      said = true;
    }
    cv_.wait(lock);
  }
  if (stop_now_) {
    // At once (or fatally): give the running trials back, one attempt.
    std::vector<Lease> running = book_.RunningLeases();
    lock.unlock();
    if (!running.empty()) spdlog::warn("abandoning {} running trial(s)", running.size());
    Release(std::move(running), [] { return true; });
  } else {
    lock.unlock();
    for (std::thread& t : pool_) t.join();
  }
  lock.lock();
  report_exit_ = true;
  WakeAll();
  lock.unlock();
  reporter_.join();
  lock.lock();
  heartbeat_exit_ = true;
  WakeAll();
  lock.unlock();
  heartbeat_.join();
  Leave();
}

grpc::Status Worker::CallRelease(v1::ReleaseTrialsRequest& req, const GiveUp& give_up, bool reregister,
                                 std::chrono::milliseconds timeout) {
  return Call(
      "ReleaseTrials",
      [&](grpc::ClientContext& ctx, std::int64_t id) {
        req.set_worker_id(id);
        v1::ReleaseTrialsResponse resp;
        return stub_->ReleaseTrials(&ctx, req, &resp);
      },
      give_up, reregister, timeout);
}

void Worker::Leave() {
  v1::ReleaseTrialsRequest req;
  req.set_leaving(true);
  const grpc::Status s = CallRelease(req, [] { return true; }, /*reregister=*/false, std::chrono::milliseconds(2000));
  if (s.ok()) {
    spdlog::info("told {} that worker {} leaves", opts_.server, worker_id_.load());
  } else {
    spdlog::warn("could not tell {} that this worker leaves ({}); it will be listed as silent", opts_.server,
                 Describe(s));
  }
}

void Worker::PoolLoop() {
  std::unique_lock lock(mu_);
  for (;;) {
    // Once stopped, start nothing new: Shutdown() releases what is queued.
    work_cv_.wait(lock, [this] { return stop_ || pool_exit_ || book_.queued() > 0; });
    if (stop_) return;
    QueuedTrial trial;
    RunningTrial record;
    if (!book_.Start(stop_now_, &trial, &record)) return;
    const TrialKey key{trial.sweep_id, trial.index};
    if (book_.queued() < sizer_.LowWater()) claim_cv_.notify_one();  // the claimer may want more
    lock.unlock();
    spdlog::debug("sweep {} trial {} started", key.first, key.second);
    bool streamed = false;
    const auto started = std::chrono::steady_clock::now();
    Outcome o = RunOne(trial, record.watched, *record.control, streamed);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    lock.lock();
    if (o.ok) sizer_.Ran(took);
    const int attempt = book_.Finish(key).attempt;  // trial.attempt, or a later lease of it (LeaseBook::Add)
    // Shutdown() waits for the running trials only once one of these is set.
    if (pool_exit_ || stop_) cv_.notify_all();
    // The speed (LowWater) changed.
    if (book_.queued() < sizer_.LowWater()) claim_cv_.notify_one();
    if (o.stopped) ++stats_.stopped;
    if (stop_now_) continue;  // abandoned: its lease was released
    if (o.stopped) {
      // Its sweep was cancelled: vigild queued the trial again (for a
      // resumed sweep, say) and wants no result of this lease.
      spdlog::info("sweep {} trial {}: sweep cancelled; trial {}", key.first, key.second, o.failure.error());
      continue;
    }
    if (o.worker_fault && stop_) {
      // Most likely the fetch gave up because we are stopping: not an
      // error, just a trial given back unrun with the queued ones.
      book_.Requeue(std::move(trial));
      continue;
    }
    if (o.worker_fault) {
      // Ours, not the trial's: it goes back, and so does every queued trial
      // (they would most likely meet the same error); the claim thread
      // sends them and backs off.
      ++stats_.worker_errors;
      ++errors_in_row_;
      book_.Fault(key, attempt, o.failure.error());
      WakeAll();
      continue;
    }
    book_.Unreported(key, attempt);
    bool wake_reporter = false;
    if (o.ok) {
      ++stats_.run;
      errors_in_row_ = 0;
      wake_reporter = outbox_.Add(std::move(o.result), std::chrono::steady_clock::now());
    } else {
      ++stats_.failed;
      wake_reporter = outbox_.Add(std::move(o.failure), std::chrono::steady_clock::now());
    }
    // The reporter waits without a timeout while the outbox is empty, and
    // until the oldest entry's interval ends while it is not full.
    if (wake_reporter) report_cv_.notify_one();
    if (streamed) ++stats_.telemetry_streams;
  }
}

Worker::Outcome Worker::RunOne(const QueuedTrial& trial, std::shared_ptr<const std::atomic<bool>> watched,
                               TrialControl& control, bool& streamed) {
  try {
    return RunBody(trial, std::move(watched), control, streamed);
  } catch (const std::bad_alloc&) {
    // Memory is this machine's, not the trial's: another worker may have more.
    spdlog::warn("sweep {} trial {}: out of memory", trial.sweep_id, trial.index);
    Outcome o;
    o.worker_fault = true;
    o.failure.set_sweep_id(trial.sweep_id);
    o.failure.set_index(trial.index);
    o.failure.set_error("out of memory on this worker");
    return o;
  }
}

Worker::Outcome Worker::RunBody(const QueuedTrial& trial, std::shared_ptr<const std::atomic<bool>> watched,
                                TrialControl& control, bool& streamed) {
  Outcome o;
  auto fail = [&](const Status& s) {
    spdlog::warn("sweep {} trial {}: {}", trial.sweep_id, trial.index, s.message());
    o.failure.set_sweep_id(trial.sweep_id);
    o.failure.set_index(trial.index);
    o.failure.set_error(s.message());
    return o;
  };
  auto ours = [&](const Status& s) {
    o.worker_fault = true;
    return fail(s);
  };
  TrialParams p = trial.plan->Trial(static_cast<std::uint64_t>(trial.index)).params;
  if (Status s = p.Validate(); !s.ok()) return fail(s);
  std::string sha256;
  {
    std::lock_guard lock(mu_);
    if (auto it = map_sha256_.find(p.map); it != map_sha256_.end()) sha256 = it->second;
  }
  MapFault fault = MapFault::kNone;
  auto bundle = maps_.Get(p.map, sha256, &fault);
  if (!bundle.ok()) return fault == MapFault::kTrial ? fail(bundle.status()) : ours(bundle.status());
  auto world = worlds_.Get(bundle.value(), p);
  if (!world.ok()) return fail(world.status());
  // A trial nobody watches runs without a sink, so that it may skip what
  // only telemetry reads (core/trial.cc); one watched from its start runs
  // with it. A watch that begins midway stops the bare run (LeaseBook::Watch)
  // and the trial runs again with its sink, streaming from the step the
  // watcher joined at: the same frames, bit for bit, as a run that had the
  // sink all along, for a few milliseconds run twice.
  const TrialKey key{trial.sweep_id, trial.index};
  int first_step = 1;
  bool with_sink = watched->load(std::memory_order_relaxed);
  Result<TrialResult> r = Status::Cancelled("not run");  // set by one run or the other
  if (!with_sink) {
    {
      std::lock_guard lock(mu_);
      book_.SetBare(key, true);
    }
    r = RunTrial(*world.value(), p, nullptr, &control);
    std::lock_guard lock(mu_);
    book_.SetBare(key, false);
    // Stopped for a watch, not for a cancel or Stop(now): run it again.
    with_sink = !r.ok() && r.status().code() == Status::Code::kCancelled &&
                watched->load(std::memory_order_relaxed) && !stop_now_ && !book_.cancelled(key);
    if (with_sink) {
      first_step = control.steps_done.load(std::memory_order_relaxed) + 1;
      control.stop = false;
      control.steps_done = 0;
    }
  }
  if (with_sink) {
    LateTelemetry telemetry(*stub_, trial.sweep_id, trial.index, opts_.telemetry_timeout, opts_.token,
                            std::move(watched), first_step);
    r = RunTrial(*world.value(), p, &telemetry, &control);
    streamed = telemetry.opened();
    if (streamed) {
      const grpc::Status ts = telemetry.Finish();
      if (!ts.ok()) {
        spdlog::warn("sweep {} trial {}: telemetry stream: {}", trial.sweep_id, trial.index, Describe(ts));
      }
    }
  }
  if (!r.ok() && r.status().code() == Status::Code::kCancelled) {
    o.stopped = true;
    o.failure.set_error(r.status().message());
    return o;
  }
  if (!r.ok()) return fail(r.status());
  spdlog::debug("sweep {} trial {} done", trial.sweep_id, trial.index);
  FillTrialOutcome(trial.sweep_id, trial.index, r.value(), bundle.value()->sha256(), &o.result);
  o.ok = true;
  return o;
}

void Worker::ReportLoop() {
  std::unique_lock lock(mu_);
  for (;;) {
    if (!outbox_.Due(std::chrono::steady_clock::now(), report_exit_)) {
      if (outbox_.size() == 0 && report_exit_) return;
      if (outbox_.size() == 0) {
        report_cv_.wait(lock);
      } else {
        report_cv_.wait_until(lock, outbox_.due_at());
      }
      continue;
    }
    // At most report_every per call, also after an outage left thousands.
    v1::ReportResultsRequest req;
    const std::vector<TrialKey> keys = outbox_.Take(&req);
    lock.unlock();
    v1::ReportResultsResponse resp;
    const grpc::Status s = Call(
        "ReportResults",
        [&](grpc::ClientContext& ctx, std::int64_t id) {
          req.set_worker_id(id);
          return stub_->ReportResults(&ctx, req, &resp);
        },
        [this] { return stop_now_; });
    lock.lock();
    book_.Acknowledged(keys);
    if (s.ok()) {
      stats_.reported += static_cast<std::int64_t>(keys.size());
      spdlog::debug("reported {} result(s), {} failure(s): {} stored, {} duplicate(s)", req.results_size(),
                    req.failures_size(), resp.stored(), resp.duplicates());
    } else {
      // Given up (stopping at once) or refused: the leases will expire and
      // the trials run again elsewhere.
      stats_.abandoned += static_cast<std::int64_t>(keys.size());
      spdlog::error("ReportResults: {}; {} result(s) not reported", Describe(s), keys.size());
    }
    cv_.notify_all();
  }
}

void Worker::HeartbeatLoop() {
  for (;;) {
    {
      std::unique_lock lock(mu_);
      if (cv_.wait_for(lock, std::chrono::milliseconds(heartbeat_ms_.load()), [this] { return heartbeat_exit_; })) {
        return;
      }
    }
    v1::HeartbeatRequest req;
    v1::HeartbeatResponse resp;
    const grpc::Status s = Call(
        "Heartbeat",
        [&](grpc::ClientContext& ctx, std::int64_t id) {
          {
            // What we hold now, on every attempt.
            std::lock_guard lock(mu_);
            req.Clear();
            req.set_worker_id(id);
            for (const Lease& l : book_.Held()) *req.add_held() = ToRef(l);
          }
          resp.Clear();
          return stub_->Heartbeat(&ctx, req, &resp);
        },
        [this] { return heartbeat_exit_; });
    if (!s.ok()) {
      if (!Retryable(s)) spdlog::warn("Heartbeat: {}", Describe(s));
      continue;
    }
    const std::vector<Lease> lost = ToLeases(resp.lost()), cancelled = ToLeases(resp.cancelled()),
                             watched = ToLeases(resp.watched());
    std::lock_guard lock(mu_);
    stats_.dropped += book_.DropLost(lost);
    book_.Cancel(cancelled);
    book_.Watch(watched);
    WakeAll();  // queued trials may have been dropped
  }
}

// ---------------------------------------------------------------- calls

grpc::Status Worker::Call(const char* what, const Rpc& rpc, const GiveUp& give_up, bool reregister,
                          std::chrono::milliseconds timeout) {
  std::int64_t id = 0;  // the worker id of the latest attempt
  RpcRetry::Hooks hooks;
  hooks.attempt = [&](RpcRetry::Deadline deadline) {
    id = worker_id_.load();
    grpc::ClientContext ctx;
    ctx.set_deadline(deadline);
    if (!opts_.token.empty()) ctx.AddMetadata("authorization", BearerValue(opts_.token));
    return rpc(ctx, id);
  };
  if (reregister) hooks.reregister = [&] { return Reregister(id, give_up); };
  hooks.wait = [&](std::chrono::milliseconds delay) { return WaitToRetry(delay, give_up); };
  int failed = 0;
  const grpc::Status s = retry_.Call(what, hooks, timeout, &failed);
  if (s.ok() && failed > 0) {
    std::lock_guard lock(mu_);
    ++server_back_;  // the server is back: the other threads retry now
    WakeAll();
  }
  return s;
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

void Worker::Release(std::vector<Lease> leases, const GiveUp& give_up, const std::string& worker_error) {
  if (leases.empty()) return;
  v1::ReleaseTrialsRequest req;
  for (const Lease& l : leases) *req.add_trials() = ToRef(l);
  req.set_worker_error(worker_error);
  const grpc::Status s = CallRelease(req, give_up);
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

}  // namespace vigil::worker
