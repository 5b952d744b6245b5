// Worker: the body of vigil-worker — claims trials from vigild, runs them on
// the core and reports their results. It composes the plain parts
// (lease_book.h, sweep_plans.h, result_outbox.h, claim_sizer.h, rpc_retry.h,
// map_supply.h, telemetry_stream.h) and owns the threads; worker.cc explains them.
#pragma once

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/status.h"
#include "core/sweep_spec.h"
#include "core/trial_control.h"
#include "core/world_cache.h"
#include "vigil/v1/vigil.grpc.pb.h"
#include "worker/claim_sizer.h"
#include "worker/lease_book.h"
#include "worker/map_supply.h"
#include "worker/result_outbox.h"
#include "worker/rpc_retry.h"
#include "worker/sweep_plans.h"

namespace vigil::worker {

struct WorkerOptions {
  std::string server = "127.0.0.1:50051";  // vigild's address
  std::string name;                        // how the server lists this worker
  std::string host;                        // this machine, for the server's records
  int threads = 1;                         // trials run at once
  int batch = 4;                           // trials asked for per claim (at least)
  // > 0: claims are sized to the worker's speed (trials per second, from the
  // trials it ran): it keeps about this much work queued, claiming again
  // when half of it is left, and asks for at least `batch`. 0: a claim of
  // `batch` whenever fewer than `threads` trials wait.
  std::chrono::milliseconds queue_ahead{0};
  std::int64_t max_trials = 0;             // > 0: claim no more than this many in all, then finish
  bool once = false;                       // finish when a claim returns nothing
  std::vector<std::string> map_path;       // local maps (an override of vigild's), the whole search path; empty: none
  std::string cache_dir;                   // keep maps fetched from vigild here ("" : in memory only)
  std::int64_t max_map_bytes = 256 << 20;  // the largest map (all its files) accepted from vigild
  std::string token;                       // vigild's bearer token, "" for none
  std::shared_ptr<grpc::ChannelCredentials> credentials;  // null: plaintext

  // Timing; the defaults are the production values, tests shorten them.
  int report_every = 500;                                  // results per report, at most...
  std::chrono::milliseconds report_interval{200};          // ...or the oldest has waited this long
  std::chrono::milliseconds rpc_timeout{10'000};           // deadline of every unary call
  std::chrono::milliseconds telemetry_timeout{3'600'000};  // deadline of a telemetry stream
  std::chrono::milliseconds backoff_initial{100};          // first retry delay, doubling...
  std::chrono::milliseconds backoff_max{5'000};            // ...up to this
  std::chrono::milliseconds reconnect_max{1'000};          // gRPC's reconnects to a lost vigild, at most this far apart
  std::chrono::milliseconds idle_poll{1'000};              // how long a claim waits for trials (vigild holds it), or after one returned nothing
  std::chrono::milliseconds error_backoff_initial{1'000};  // after an error of this worker's own, doubling...
  std::chrono::milliseconds error_backoff_max{60'000};     // ...up to this, until a trial runs again
  std::chrono::milliseconds map_timeout{120'000};          // deadline of a map fetch (maps can be large)
};

// Counters since construction, for logs and tests.
struct WorkerStats {
  std::int64_t claimed = 0;    // leases received (duplicates of held trials not counted)
  std::int64_t run = 0;        // trials run to the end
  std::int64_t failed = 0;     // trials reported as failures: their own error (bad params, a map nobody has)
  std::int64_t worker_errors = 0;  // trials given back for an error of this worker's own (see Worker)
  std::int64_t dropped = 0;    // queued trials dropped unrun because their lease was lost
  std::int64_t released = 0;   // leases given back unrun
  std::int64_t reported = 0;   // results and failures the server acknowledged
  std::int64_t abandoned = 0;  // results never acknowledged (given up on, or refused)
  std::int64_t telemetry_streams = 0;
  std::int64_t stopped = 0;    // running trials stopped midway: their sweep was cancelled, or Stop(now)
  std::int64_t retried = 0;    // calls that failed for an unreachable server and were tried again
};

// A Worker serves one vigild. Run() registers (worker protocol
// WORKER_PROTOCOL_RANGES), then claims trials in batches — ranges of a
// sweep, whose parameters it decodes from the sweep's plan (PlanSweep) —
// runs them on `threads` threads sharing one WorldCache, and
// reports their outcomes in batches, while a heartbeat thread keeps its leases
// alive, drops queued trials whose lease was lost, stops running trials
// whose sweep was cancelled (between two steps; nothing is reported for
// them) and learns which trials are watched. Every trial runs with a LateTelemetry sink
// (telemetry_stream.h) that costs one flag read per step until the trial is
// watched: a range with send_telemetry, or a trial watched when it starts,
// streams from its first step; one that becomes watched while running (a
// heartbeat names it) opens its stream then and sends every later step.
//
// Maps come from a MapSupply pinned to the hashes each claim carries: a
// local copy (map_path) if its hash is vigild's, else the cache folder, else
// vigild itself. Each result names the hash of the map it ran on.
//
// Errors are sorted by whose fault they are. A trial's own (its parameters
// cannot run; a map that exists nowhere) is reported as a failure with the
// reason. An error of this worker's own (a map it cannot get or check, no
// memory) is not the trial's: the trial, and the trials queued behind it,
// are given back with the error (ReleaseTrials' worker_error), and the
// worker backs off before claiming again (error_backoff_initial, doubling
// to error_backoff_max; a trial that runs ends it). vigild, for its part,
// stops leasing to a worker that keeps failing: a claim then returns
// nothing and a reason, which is logged and waited out. A range whose
// sweep this worker plans otherwise than vigild (another version of vigil)
// is given back the same way, as this worker's error, with the trials of
// that range alone.
//
// When vigild is unreachable (UNAVAILABLE, DEADLINE_EXCEEDED, or CANCELLED
// by a server shutting down) every call is retried with exponential backoff
// and jitter, forever: finished results wait in memory and are reported
// when the server returns (so a graceful stop waits for it too, until a
// second Stop()); when the server no longer knows this worker (NOT_FOUND)
// the worker registers again. A report the server refuses for another
// reason is logged and dropped (its leases expire; the trials run again).
//
// Run() returns
//  - after Stop(): claims stop, unstarted trials' leases are released,
//    running trials finish and their results are reported;
//  - after Stop(/*now=*/true) (or a second Stop()): at once — the leases of
//    queued and running trials are released, results already finished get
//    one attempt to be reported, and running trials are stopped at their
//    next step and abandoned (busy() is true until their threads have seen
//    the stop; the destructor waits for that);
//  - with options.once, when a claim returns nothing and the trials held
//    are done and reported; with options.max_trials, when that many have
//    been claimed, run and reported.
// It returns OK in those cases, and an error for a fatal problem: the
// server refused to register the worker or to hand out trials (not
// "unavailable": the wrong server, a bad request).
//
// Thread safety: Stop(), stats(), busy() and running() may be called from any thread
// at any time (also before Run(), which then returns at once). Run() is
// called once. Stop() takes a mutex, so it must not be called from a signal
// handler (use a self-pipe or sigwait thread).
class Worker {
 public:
  explicit Worker(WorkerOptions options);
  ~Worker();
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  Status Run();
  void Stop(bool now = false);

  WorkerStats stats() const;
  bool busy() const;  // some trial is still running
  std::vector<TrialProgress> running() const;  // the trials running now, in (sweep, index) order

 private:
  using Rpc = std::function<grpc::Status(grpc::ClientContext& ctx, std::int64_t worker_id)>;
  using GiveUp = std::function<bool()>;  // evaluated with mu_ held
  struct Outcome;

  // The threads.
  void ClaimLoop();  // Run()'s own thread
  void PoolLoop();
  void ReportLoop();
  void HeartbeatLoop();
  void Shutdown();

  // Runs one trial; `streamed` says whether its telemetry was sent (it is
  // when `watched` is true at the start or turns true while it runs).
  // `control` stops it between steps and follows its progress.
  Outcome RunOne(const QueuedTrial& trial, std::shared_ptr<const std::atomic<bool>> watched, TrialControl& control,
                 bool& streamed);
  Outcome RunBody(const QueuedTrial& trial, std::shared_ptr<const std::atomic<bool>> watched, TrialControl& control,
                  bool& streamed);
  // Gives `leases` back (ReleaseTrials), with `worker_error` if it is for
  // an error of this worker's own.
  void Release(std::vector<Lease> leases, const GiveUp& give_up, const std::string& worker_error = "");
  // Gives trials back for an error of this worker's own, then waits out
  // the back-off before the next claim; with `lock` (on mu_) held.
  void GiveBackAndBackOff(std::vector<Lease> leases, const std::string& error, std::unique_lock<std::mutex>& lock);
  // The last call of a worker that exits: vigild lists it as left at once
  // instead of as connected until it falls silent. One try, briefly.
  void Leave();
  // One ReleaseTrials call through Call(), with the worker's id filled in;
  // Release and Leave differ only in how long and how often they try.
  grpc::Status CallRelease(v1::ReleaseTrialsRequest& req, const GiveUp& give_up, bool reregister = true,
                           std::chrono::milliseconds timeout = std::chrono::milliseconds(0));
  // vigild's copy of a map (MapSupply's Fetch).
  Result<MapFileSet> FetchMap(const std::string& name, std::string* sha256);
  void Fatal(const std::string& message);
  void WakeAll();  // with mu_ held: every waiter checks its condition again

  // Calls `rpc` through retry_, with this worker's id and token, until it
  // succeeds, fails with a status that is not worth retrying, or give_up()
  // holds between attempts. NOT_FOUND (with `reregister`) registers again.
  grpc::Status Call(const char* what, const Rpc& rpc, const GiveUp& give_up, bool reregister = true,
                    std::chrono::milliseconds timeout = std::chrono::milliseconds(0));
  // Waits `delay` before a retry, or less: until give_up() holds (then
  // false), another call got through, or channel_ is READY again after it
  // was not (so a returning vigild is used at once, not after a backoff of
  // up to backoff_max). Checks each every 50 ms, waiting on channel_'s
  // state in between.
  bool WaitToRetry(std::chrono::milliseconds delay, const GiveUp& give_up);
  void SetReconnectArgs(grpc::ChannelArguments& args) const;
  grpc::Status Register(const GiveUp& give_up);
  grpc::Status Reregister(std::int64_t stale_id, const GiveUp& give_up);

  const WorkerOptions opts_;
  const RpcRetry retry_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::WorkerService::Stub> stub_;
  std::shared_ptr<grpc::Channel> map_channel_;  // its own, to bound a map's size (max_map_bytes)
  std::unique_ptr<v1::MapService::Stub> map_stub_;
  MapSupply maps_;
  WorldCache worlds_;

  std::mutex reg_mu_;  // serialises (re-)registration; taken before mu_, never while holding it
  std::atomic<std::int64_t> worker_id_{0};
  std::atomic<std::int64_t> heartbeat_ms_{1000};

  mutable std::mutex mu_;
  // Who waits for what (worker.cc, "Waking"): a change a waiter may be
  // waiting for notifies its variable; WakeAll() notifies all four.
  std::condition_variable cv_;        // Shutdown(), the heartbeat's pause, the retries' backoff
  std::condition_variable claim_cv_;  // the claimer: the queue below low water, a fault, stop_
  std::condition_variable work_cv_;   // the pool threads: a queued trial, stop_, pool_exit_
  std::condition_variable report_cv_;  // the reporter: the outbox due, report_exit_
  LeaseBook book_;                    // every trial held
  ResultOutbox outbox_;               // finished, not yet sent
  ClaimSizer sizer_;
  SweepPlans plans_;                  // the sweeps planned here
  std::map<std::string, std::string> map_sha256_;  // map -> content hash, from the latest claims
  int errors_in_row_ = 0;                          // our own errors since a trial last ran
  bool stop_ = false;                              // no more claims (Stop(), a fatal error)
  bool stop_now_ = false;                          // do not wait for anything
  bool pool_exit_ = false;                         // pool threads end once the queue is empty
  bool report_exit_ = false;                       // the reporter flushes what it has and ends
  bool heartbeat_exit_ = false;
  std::int64_t server_back_ = 0;  // calls that succeeded after failing: ends everyone's backoff
  Status fatal_;
  WorkerStats stats_;

  std::vector<std::thread> pool_;
  std::thread reporter_, heartbeat_;
};

}  // namespace vigil::worker
