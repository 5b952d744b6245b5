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
// 500 the size of a batch (about 300 kB). It was 50: a paper trial takes
// 0.7 ms, so a worker thread reported 30 times a second, and each of those
// transactions cost vigild more than the 50 rows in it (issue 15).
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
// waiting. With one condition variable notified by every change, each
// trial woke every thread (the claimer, the reporter and the heartbeat:
// about six context switches a trial), which cost the paper preset's
// workers about 10% more CPU than the same trials in one process (issue 13).
// The rare changes (stop, an error of our own, a claim's or a heartbeat's
// answer) WakeAll().
//
// The file is the worker's life cycle, its claims, its pool and its
// heartbeats; rpc_retry.{h,cc} are its calls to vigild and how they are
// retried, result_outbox.cc the reporter.
//
// Failures: every RPC has a deadline and is retried with capped exponential
// backoff while the server is unreachable; results wait in the outbox
// meanwhile (their leases may expire, which is harmless: trials are
// deterministic and the server keeps the first result it gets).
//
// A worker's own errors (worker.h): the pool thread that meets one moves
// its trial and every queued trial to faulty_ — they would most likely meet
// it too — and the claim thread gives them back with the error, then waits
// out a capped exponential backoff before it claims again. Running trials
// (other threads, other maps) finish as usual.
#include "worker/worker.h"

#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>

#include "core/trial.h"
#include "core/trial_table.h"
#include "proto/api_json.h"
#include "proto/rpc_credentials.h"
#include "proto/trial_result_proto.h"
#include "worker/rpc_retry.h"
#include "worker/telemetry_stream.h"

namespace vigil::worker {

namespace {

v1::TrialRef MakeRef(std::int64_t sweep_id, std::int64_t index, int attempt) {
  v1::TrialRef r;
  r.set_sweep_id(sweep_id);
  r.set_index(index);
  r.set_attempt(attempt);
  return r;
}

// A lost ref names a lease; attempt 0 (a server that does not send it)
// matches any attempt.
bool SameLease(const v1::TrialRef& ref, int attempt) { return ref.attempt() == 0 || ref.attempt() == attempt; }

// Plans kept for sweeps a claim may lease again; the oldest go first (a
// trial queued still holds its plan).
constexpr std::size_t kMaxPlans = 16;


}  // namespace

// No limits of our own: vigild applied its limits when it accepted the sweep.
Result<std::shared_ptr<const SweepPlan>> PlanSweep(std::int64_t sweep_id, const v1::SweepPlanSource& source) {
  MapSourcesLookup lookup = [&source](const std::string& map) -> std::optional<std::vector<std::string>> {
    auto it = source.map_sources().find(map);
    if (it == source.map_sources().end()) return std::nullopt;
    return std::vector<std::string>(it->second.names().begin(), it->second.names().end());
  };
  SweepLimits limits;
  limits.max_trials = std::numeric_limits<std::uint64_t>::max();
  limits.max_spec_bytes = std::numeric_limits<std::size_t>::max();
  auto spec = ParseSweepSpec(source.spec_json(), lookup, limits);
  if (!spec.ok()) {
    return Status::InvalidArgument("sweep " + std::to_string(sweep_id) + ": its spec does not parse here: " +
                                   spec.status().message());
  }
  auto plan = std::make_shared<const SweepPlan>(std::move(spec).value());
  if (plan->size() != static_cast<std::uint64_t>(source.total())) {
    return Status::InvalidArgument("sweep " + std::to_string(sweep_id) + ": planned here as " +
                                   std::to_string(plan->size()) + " trials, by vigild as " +
                                   std::to_string(source.total()));
  }
  return plan;
}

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
      maps_(opts_.map_path, opts_.cache_dir,
            [this](const std::string& name, std::string* sha256) { return FetchMap(name, sha256); }),
      // Bundles come from maps_, pinned to their hashes; never loaded by name.
      worlds_([](const std::string& m) -> Result<std::shared_ptr<const MapBundle>> {
        return Status::NotFound("map " + m + ": not loaded by name here");
      }) {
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
    for (auto& [key, control] : controls_) control->stop = true;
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
  return !running_.empty();
}

std::vector<TrialProgress> Worker::running() const {
  std::lock_guard lock(mu_);
  std::vector<TrialProgress> out;
  for (const auto& [key, control] : controls_) {
    out.push_back({key.first, key.second, control->steps_done.load(std::memory_order_relaxed)});
  }
  return out;
}

void Worker::Fatal(const std::string& message) {
  spdlog::error("{}", message);
  std::lock_guard lock(mu_);
  if (fatal_.ok()) fatal_ = Status::IoError(message);
  stop_ = stop_now_ = true;
  for (auto& [key, control] : controls_) control->stop = true;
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

void Worker::ClaimLoop() {
  for (;;) {
    int want = 0;
    v1::ClaimTrialsRequest req;
    {
      std::unique_lock lock(mu_);
      claim_cv_.wait(lock, [&] { return stop_ || !faulty_.empty() || queue_.size() < LowWater(); });
      if (stop_) return;
      if (!faulty_.empty()) {
        // An error of our own: give the trials back with it, then wait
        // before asking for more (the map may come back, memory free up).
        std::vector<v1::TrialRef> refs = std::move(faulty_);
        faulty_.clear();
        const std::string error = faulty_error_;
        const int in_row = errors_in_row_;
        const auto delay = ErrorBackoff(in_row, opts_.error_backoff_initial, opts_.error_backoff_max);
        lock.unlock();
        Release(std::move(refs), [this] { return stop_now_; }, error);
        spdlog::warn("backing off {} ms after an error of this worker ({} in a row)", delay.count(), in_row);
        lock.lock();
        claim_cv_.wait_for(lock, delay, [this] { return stop_; });
        continue;
      }
      want = ClaimSize();
      if (opts_.max_trials > 0) {
        if (stats_.claimed >= opts_.max_trials) return;
        want = static_cast<int>(std::min<std::int64_t>(want, opts_.max_trials - stats_.claimed));
      }
      for (const auto& [sweep, plan] : plans_) req.add_planned_sweeps(sweep);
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
    std::map<std::int64_t, Result<std::shared_ptr<const SweepPlan>>> fresh;
    for (const auto& [sweep, source] : resp.plans()) fresh.emplace(sweep, PlanSweep(sweep, source));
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
    std::vector<v1::TrialRef> unplannable;
    std::string unplannable_why;
    const int added = Enqueue(resp, fresh, unplannable, unplannable_why);
    stats_.claimed += added;
    spdlog::debug("claimed {} trial(s)", added);
    WakeAll();
    if (!unplannable.empty()) {
      // This build cannot run them as vigild plans them: an error of its
      // own, so that vigild pauses it rather than hand them back at once.
      lock.unlock();
      Release(std::move(unplannable), [this] { return stop_now_; }, unplannable_why);
    }
  }
}

int Worker::Enqueue(v1::ClaimTrialsResponse& resp,
                    std::map<std::int64_t, Result<std::shared_ptr<const SweepPlan>>>& fresh,
                    std::vector<v1::TrialRef>& unplannable, std::string& unplannable_why) {
  // Where each queued trial is, to find the ones leased to us again.
  std::map<Key, std::size_t> where;
  for (std::size_t i = 0; i < queue_.size(); ++i) where.emplace(Key{queue_[i].sweep_id, queue_[i].index}, i);
  int added = 0;
  auto add = [&](Queued&& t) {
    const Key key{t.sweep_id, t.index};
    if (auto q = where.find(key); q != where.end()) {
      queue_[q->second] = std::move(t);  // leased to us again (the old lease expired): keep the new attempt
      return;
    }
    // Already running or done here (our old lease expired, say while the
    // server was away, and the trial came back to us): the result we
    // report settles it. Keep the new attempt so that the heartbeats
    // extend the lease the server now knows; with the old one they would
    // be told it is lost, the new lease would run out too and count as
    // yet another attempt (up to failing the trial for good).
    if (auto r = running_.find(key); r != running_.end()) {
      r->second = t.attempt;
      return;
    }
    if (auto u = unreported_.find(key); u != unreported_.end()) {
      u->second = t.attempt;
      return;
    }
    where.emplace(key, queue_.size());
    queue_.push_back(std::move(t));
    ++added;
  };
  for (auto& [sweep, plan] : fresh) {
    if (plan.ok()) plans_[sweep] = plan.value();
  }
  for (const v1::TrialRange& r : resp.ranges()) {
    std::shared_ptr<const SweepPlan> plan;
    std::string why;
    if (auto f = fresh.find(r.sweep_id()); f != fresh.end() && !f->second.ok()) {
      why = f->second.status().message();
    } else if (auto known = plans_.find(r.sweep_id()); known == plans_.end()) {
      why = "sweep " + std::to_string(r.sweep_id()) + ": vigild sent no plan";
    } else if (r.first() < 0 || r.count() < 1 ||
               static_cast<std::uint64_t>(r.first()) + static_cast<std::uint64_t>(r.count()) > known->second->size()) {
      why = "sweep " + std::to_string(r.sweep_id()) + ": trials " + std::to_string(r.first()) + " + " +
            std::to_string(r.count()) + " are not all in its plan of " + std::to_string(known->second->size());
    } else if (known->second->Trial(static_cast<std::uint64_t>(r.first())).params.seed != r.first_seed()) {
      why = "sweep " + std::to_string(r.sweep_id()) + ": trial " + std::to_string(r.first()) +
            " has another seed here than on vigild (vigil versions that expand specs differently?)";
    } else {
      plan = known->second;
    }
    if (!plan) {
      spdlog::warn("{}; giving the range back", why);
      unplannable_why = why;
      for (std::int64_t i = 0; i < std::max(0, r.count()) && i < 10000; ++i) {
        unplannable.push_back(MakeRef(r.sweep_id(), r.first() + i, r.attempt()));
      }
      continue;
    }
    for (std::int64_t i = r.first(); i < r.first() + r.count(); ++i) {
      add(Queued{r.sweep_id(), i, r.attempt(), r.send_telemetry(), plan});
    }
  }
  while (plans_.size() > kMaxPlans) plans_.erase(plans_.begin());
  return added;
}

double Worker::TrialsPerSecond() const {
  return trial_seconds_ > 0 ? opts_.threads / trial_seconds_ : 0;
}

std::size_t Worker::LowWater() const {
  const double rate = TrialsPerSecond();
  const auto threads = static_cast<std::size_t>(opts_.threads);
  if (opts_.queue_ahead.count() <= 0 || rate <= 0) return threads;
  const double half = rate * static_cast<double>(opts_.queue_ahead.count()) / 2000.0;
  return std::max(threads, static_cast<std::size_t>(std::min(half, 10000.0)));
}

int Worker::ClaimSize() const {
  const double rate = TrialsPerSecond();
  if (opts_.queue_ahead.count() <= 0 || rate <= 0) return opts_.batch;
  const double ahead = rate * static_cast<double>(opts_.queue_ahead.count()) / 1000.0;
  const double want = std::min(ahead, 10000.0) - static_cast<double>(queue_.size());
  return std::clamp(static_cast<int>(want), opts_.batch, 10000);
}

void Worker::Shutdown() {
  std::unique_lock lock(mu_);
  pool_exit_ = true;
  WakeAll();
  // Wait for the trials held to be done; once stopped, the ones not started
  // are given back instead (a Stop() may come at any point of this wait).
  for (bool said = false;;) {
    if (!faulty_.empty()) {
      std::vector<v1::TrialRef> refs = std::move(faulty_);
      faulty_.clear();
      const std::string error = faulty_error_;
      lock.unlock();
      Release(std::move(refs), [this] { return stop_now_; }, error);
      lock.lock();
      continue;
    }
    if (stop_ && !queue_.empty()) {
      std::vector<v1::TrialRef> unstarted;
      for (const Queued& t : queue_) unstarted.push_back(MakeRef(t.sweep_id, t.index, t.attempt));
      queue_.clear();
      lock.unlock();
      Release(std::move(unstarted), [this] { return stop_now_; });
      lock.lock();
      continue;
    }
    if (stop_now_ || (queue_.empty() && running_.empty() && faulty_.empty())) break;
    if (stop_ && !said) {
      spdlog::info("waiting for {} running trial(s) to finish", running_.size());
      said = true;
    }
    cv_.wait(lock);
  }
  if (stop_now_) {
    // At once (or fatally): give the running trials back, one attempt.
    std::vector<v1::TrialRef> running;
    for (const auto& [key, attempt] : running_) running.push_back(MakeRef(key.first, key.second, attempt));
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

void Worker::Leave() {
  v1::ReleaseTrialsRequest req;
  req.set_leaving(true);
  const grpc::Status s = Call(
      "ReleaseTrials",
      [&](grpc::ClientContext& ctx, std::int64_t id) {
        req.set_worker_id(id);
        v1::ReleaseTrialsResponse resp;
        return stub_->ReleaseTrials(&ctx, req, &resp);
      },
      [] { return true; }, /*reregister=*/false, std::chrono::milliseconds(2000));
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
    work_cv_.wait(lock, [this] { return stop_ || pool_exit_ || !queue_.empty(); });
    if (stop_ || queue_.empty()) return;
    const Queued trial = std::move(queue_.front());
    queue_.pop_front();
    const Key key{trial.sweep_id, trial.index};
    running_[key] = trial.attempt;
    auto watched = std::make_shared<std::atomic<bool>>(trial.send_telemetry || watched_.count(key) > 0);
    watch_flags_[key] = watched;
    auto control = std::make_shared<TrialControl>();
    if (stop_now_) control->stop = true;
    controls_[key] = control;
    if (queue_.size() < LowWater()) claim_cv_.notify_one();  // the claimer may want more
    lock.unlock();
    spdlog::debug("sweep {} trial {} started", key.first, key.second);
    bool streamed = false;
    const auto started = std::chrono::steady_clock::now();
    Outcome o = RunOne(trial, watched, *control, streamed);
    const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    lock.lock();
    if (o.ok) trial_seconds_ = trial_seconds_ > 0 ? 0.9 * trial_seconds_ + 0.1 * took : took;
    const int attempt = running_[key];  // trial.attempt, or a later lease of it (ClaimLoop)
    running_.erase(key);
    cancelled_.erase(key);
    watch_flags_.erase(key);
    controls_.erase(key);
    // Shutdown() waits for the running trials only once one of these is set.
    if (pool_exit_ || stop_) cv_.notify_all();
    // The speed (LowWater) changed.
    if (queue_.size() < LowWater()) claim_cv_.notify_one();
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
      queue_.push_front(trial);
      continue;
    }
    if (o.worker_fault) {
      // Ours, not the trial's: it goes back, and so does every queued trial
      // (they would most likely meet the same error); the claim thread
      // sends them and backs off.
      ++stats_.worker_errors;
      ++errors_in_row_;
      faulty_.push_back(MakeRef(key.first, key.second, attempt));
      for (const Queued& t : queue_) faulty_.push_back(MakeRef(t.sweep_id, t.index, t.attempt));
      queue_.clear();
      faulty_error_ = o.failure.error();
      WakeAll();
      continue;
    }
    if (results_.empty() && failures_.empty()) oldest_ = std::chrono::steady_clock::now();
    unreported_[key] = attempt;
    if (o.ok) {
      ++stats_.run;
      errors_in_row_ = 0;
      results_.push_back(std::move(o.result));
    } else {
      ++stats_.failed;
      failures_.push_back(std::move(o.failure));
    }
    // The reporter waits without a timeout while the outbox is empty, and
    // until the oldest entry's interval ends while it is not full.
    const std::size_t outbox = results_.size() + failures_.size();
    if (outbox == 1 || outbox >= static_cast<std::size_t>(std::max(1, opts_.report_every))) report_cv_.notify_one();
    if (streamed) ++stats_.telemetry_streams;
  }
}

Worker::Outcome Worker::RunOne(const Queued& lease, std::shared_ptr<const std::atomic<bool>> watched,
                               TrialControl& control, bool& streamed) {
  try {
    return RunBody(lease, std::move(watched), control, streamed);
  } catch (const std::bad_alloc&) {
    // Memory is this machine's, not the trial's: another worker may have more.
    spdlog::warn("sweep {} trial {}: out of memory", lease.sweep_id, lease.index);
    Outcome o;
    o.worker_fault = true;
    o.failure.set_sweep_id(lease.sweep_id);
    o.failure.set_index(lease.index);
    o.failure.set_error("out of memory on this worker");
    return o;
  }
}

Worker::Outcome Worker::RunBody(const Queued& lease, std::shared_ptr<const std::atomic<bool>> watched,
                                TrialControl& control, bool& streamed) {
  Outcome o;
  auto fail = [&](const Status& s) {
    spdlog::warn("sweep {} trial {}: {}", lease.sweep_id, lease.index, s.message());
    o.failure.set_sweep_id(lease.sweep_id);
    o.failure.set_index(lease.index);
    o.failure.set_error(s.message());
    return o;
  };
  auto ours = [&](const Status& s) {
    o.worker_fault = true;
    return fail(s);
  };
  TrialParams p = lease.plan->Trial(static_cast<std::uint64_t>(lease.index)).params;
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
  // with it. A watch that begins midway stops the bare run (HeartbeatLoop)
  // and the trial runs again with its sink, streaming from the step the
  // watcher joined at: the same frames, bit for bit, as a run that had the
  // sink all along, for a few milliseconds run twice.
  const Key key{lease.sweep_id, lease.index};
  int first_step = 1;
  bool with_sink = watched->load(std::memory_order_relaxed);
  Result<TrialResult> r = Status::Cancelled("not run");  // set by one run or the other
  if (!with_sink) {
    {
      std::lock_guard lock(mu_);
      bare_.insert(key);
    }
    r = RunTrial(*world.value(), p, nullptr, &control);
    std::lock_guard lock(mu_);
    bare_.erase(key);
    // Stopped for a watch, not for a cancel or Stop(now): run it again.
    with_sink = !r.ok() && r.status().code() == Status::Code::kCancelled &&
                watched->load(std::memory_order_relaxed) && !stop_now_ && !cancelled_.count(key);
    if (with_sink) {
      first_step = control.steps_done.load(std::memory_order_relaxed) + 1;
      control.stop = false;
      control.steps_done = 0;
    }
  }
  if (with_sink) {
    LateTelemetry telemetry(*stub_, lease.sweep_id, lease.index, opts_.telemetry_timeout, opts_.token,
                            std::move(watched), first_step);
    r = RunTrial(*world.value(), p, &telemetry, &control);
    streamed = telemetry.opened();
    if (streamed) {
      const grpc::Status ts = telemetry.Finish();
      if (!ts.ok()) {
        spdlog::warn("sweep {} trial {}: telemetry stream: {}", lease.sweep_id, lease.index, Describe(ts));
      }
    }
  }
  if (!r.ok() && r.status().code() == Status::Code::kCancelled) {
    o.stopped = true;
    o.failure.set_error(r.status().message());
    return o;
  }
  if (!r.ok()) return fail(r.status());
  spdlog::debug("sweep {} trial {} done", lease.sweep_id, lease.index);
  FillTrialOutcome(lease.sweep_id, lease.index, r.value(), bundle.value()->sha256(), &o.result);
  o.ok = true;
  return o;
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
            for (const Queued& t : queue_) *req.add_held() = MakeRef(t.sweep_id, t.index, t.attempt);
            for (const auto& [k, attempt] : running_) *req.add_held() = MakeRef(k.first, k.second, attempt);
            for (const auto& [k, attempt] : unreported_) *req.add_held() = MakeRef(k.first, k.second, attempt);
            for (const v1::TrialRef& r : faulty_) *req.add_held() = r;
          }
          resp.Clear();
          return stub_->Heartbeat(&ctx, req, &resp);
        },
        [this] { return heartbeat_exit_; });
    if (!s.ok()) {
      if (!Retryable(s)) spdlog::warn("Heartbeat: {}", Describe(s));
      continue;
    }
    std::lock_guard lock(mu_);
    // One pass over the queue, however many were lost (a cancelled sweep:
    // all of its trials queued here).
    std::map<Key, const v1::TrialRef*> lost;
    for (const v1::TrialRef& ref : resp.lost()) {
      const Key key{ref.sweep_id(), ref.index()};
      lost.emplace(key, &ref);
      if (running_.count(key)) {
        spdlog::info("sweep {} trial {}: lease lost while running; its result is reported anyway", key.first,
                     key.second);
      }
    }
    if (!lost.empty()) {
      const std::size_t before = queue_.size();
      std::erase_if(queue_, [&](const Queued& t) {
        auto it = lost.find({t.sweep_id, t.index});
        if (it == lost.end() || !SameLease(*it->second, t.attempt)) return false;
        spdlog::info("sweep {} trial {}: lease lost; dropped unrun", t.sweep_id, t.index);
        return true;
      });
      stats_.dropped += static_cast<std::int64_t>(before - queue_.size());
    }
    for (const v1::TrialRef& ref : resp.cancelled()) {
      if (auto c = controls_.find({ref.sweep_id(), ref.index()}); c != controls_.end()) {
        cancelled_.insert(c->first);
        c->second->stop = true;
      }
    }
    watched_.clear();
    for (const v1::TrialRef& ref : resp.watched()) watched_.emplace(ref.sweep_id(), ref.index());
    // A trial already running starts streaming from its next step; one
    // running bare is stopped and runs again with its sink (RunBody).
    for (auto& [key, flag] : watch_flags_) {
      if (!watched_.count(key) || flag->load(std::memory_order_relaxed)) continue;
      flag->store(true, std::memory_order_relaxed);
      if (bare_.count(key)) {
        if (auto c = controls_.find(key); c != controls_.end()) c->second->stop = true;
      }
    }
    WakeAll();  // queued trials may have been dropped
  }
}

}  // namespace vigil::worker
