// ExperimentStore: vigild's durable experiment queue and result table, in
// one SQLite file (docs/STORAGE.md has the schema and the state diagram).
//
// A sweep is accepted atomically: CreateSweep stores the sweep with all of
// its trials queued, or stores nothing. Trials are leased in ranges and
// get a row of their own only when they need one (lease_queue.cc, and
// docs/STORAGE.md for the layout), so a sweep of any size costs three rows
// and a claim of thousands of trials one. Workers Claim queued trials under
// time-limited leases, extend them with Heartbeat, and Report results; a
// lease that expires returns its trial to the queue. The first result
// reported for a trial is stored and the trial is done; any later report of
// it is a duplicate, ignored and returned as such so the caller can log it.
// A committed call is never lost when vigild crashes; a call that had not
// committed left no trace, so its trials are simply run again.
//
// Two kinds of error are kept apart. A trial's own error (Fail: its
// parameters cannot run) fails the trial once two different workers have
// reported one, or once it has had max_attempts leases. A worker's
// environment error (ReportWorkerError: a map it cannot get, no memory)
// gives the leases back without counting them against the trials, and is
// counted against the worker instead: after a few in a row Claim gives it
// nothing for a while, until a result of it is stored again.
//
// Only vigild opens the file, and one ExperimentStore per process. Every
// method is thread-safe (one connection behind an internal mutex), returns
// errors as values and never throws. SQLite errors become a Status that
// names the operation ("claim: database is locked"); a full disk, a
// read-only file or an I/O error is Status::IoError, the failed call has
// changed nothing, and the store keeps serving reads and recovers by itself
// once the disk is writable again. Times are milliseconds since the Unix
// epoch, passed in by the caller.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/status.h"
#include "core/trial_table.h"

namespace vigil {

enum class SweepState { kQueued, kRunning, kDone, kCancelled, kFailed };
enum class TrialPhase { kQueued, kLeased, kDone, kFailed };

// "queued", "running", ...: the words stored in the database.
const char* ToString(SweepState s);
const char* ToString(TrialPhase p);

// A trial handed to a worker; `attempt` counts leases of this trial (1 for
// the first) and tells a worker's stale lease from its current one.
struct Lease {
  std::int64_t sweep_id = 0;
  std::int64_t index = 0;
  int attempt = 0;
  bool operator==(const Lease&) const = default;
};

// One finished trial to store: its row and line, which vigild writes from
// a worker's reported outcome and the trial as planned; csv_line is
// TrialCsvLine's output (with its '\n'), kept verbatim for export;
// row.map_sha256 is stored in its own column ("" as NULL).
struct TrialOutcome {
  std::int64_t sweep_id = 0;
  std::int64_t index = 0;
  TrialRow row;
  std::string csv_line;
};

enum class ReportStatus {
  kStored,     // the trial's result: stored, the trial is done
  kDuplicate,  // the trial already had a result; nothing changed
  kUnknown,    // no such sweep or trial index, or a trial never leased to anyone
  kNotHolder,  // the trial was never leased to this worker; nothing changed
};

struct SweepInfo {
  std::int64_t id = 0;
  std::string name;
  SweepState state = SweepState::kQueued;
  std::int64_t total = 0;
  std::int64_t queued = 0, leased = 0, done = 0, failed = 0;  // trials in each phase
  std::int64_t created_ms = 0;
  std::int64_t finished_ms = 0;  // 0 while queued or running
  bool record_telemetry = false;
  std::string spec_json;  // only with SweepView::kWithSpec; else ""
};

// How much of a sweep GetSweep reads. A spec can be large (up to 1 MiB):
// only planning a sweep and GetSweep's FULL view need it, never a list, a
// progress poll or a claim.
enum class SweepView { kBasic, kWithSpec };

struct TrialState {
  TrialPhase state = TrialPhase::kQueued;
  std::int64_t worker_id = 0;         // leased: the holder; done/failed: who finished it; else 0
  std::int64_t lease_expires_ms = 0;  // leased only
  int attempts = 0;                   // leases granted so far
  std::string last_error;             // the latest failure or expired lease, "" if none
  std::int64_t finished_ms = 0;       // done or failed
  std::optional<TrialRow> row;        // done only
  std::string csv_line;               // done only
};

// A trial's state and outcome, as the trial table shows it.
struct TrialSummary {
  std::int64_t index = 0;
  TrialPhase state = TrialPhase::kQueued;
  std::int64_t worker_id = 0;  // the holder or finisher; 0 for none
  int attempts = 0;
  bool done = false;           // the outcome fields hold the result
  double idleness = 0, ttf = 0;
  bool found = false;
  int role_switches = 0;
};

// How a worker is doing, by the environment errors it reported.
struct WorkerHealth {
  std::int64_t errors = 0;           // environment errors in all
  int recent_errors = 0;             // in a row, since its last stored result
  std::string last_error;            // the latest one, "" if none
  std::int64_t last_error_ms = 0;    // when; 0 if never
  std::int64_t paused_until_ms = 0;  // Claim gives it nothing before this; 0: never paused
  // No environment error since its last stored result (or ever).
  bool healthy() const { return recent_errors == 0; }
};

// When Claim stops leasing to a worker that keeps failing: after
// pause_after environment errors in a row, for pause_ms, doubling with each
// further error up to max_pause_ms. A stored result of the worker ends it.
struct WorkerErrorPolicy {
  int pause_after = 3;
  std::int64_t pause_ms = 1000;
  std::int64_t max_pause_ms = 60000;
};

// A registered worker, the trials it holds now, and its health.
struct WorkerRecord {
  std::int64_t id = 0;
  std::string name, host;
  int threads = 0;
  std::int64_t registered_ms = 0, last_seen_ms = 0;
  std::int64_t left_ms = 0;  // when it said it exits (ExperimentStore::Leave); 0 while it runs
  std::int64_t leased = 0;
  WorkerHealth health;
};

// How many workers registration keeps, and for how long. A worker not
// heard from (registered, claimed, heartbeated, reported...) for
// forget_after_ms is forgotten: listed no more, not counted, and its row
// deleted if it never held a lease (a worker that did keeps its row, which
// its trials name). RegisterWorker refuses a worker while max_workers
// others that have not left were heard from within that time.
struct WorkerRoster {
  std::int64_t forget_after_ms = 3'600'000;
  int max_workers = 10'000;
};

// Counters since Open.
struct StoreStats {
  std::int64_t expired_leases = 0;     // leases returned to the queue by Claim
  std::int64_t duplicate_reports = 0;  // reports of trials that were already done
  std::int64_t worker_errors = 0;      // environment errors reported by workers (ReportWorkerError)
};

// What the open connection is actually running with (for vigild's startup
// log and for tests): read back from SQLite, not from the code's intent.
struct StoreSettings {
  std::string path;
  int schema_version = 0;
  std::string journal_mode;  // "wal"
  std::string synchronous;   // "normal" or "full"
  bool foreign_keys = false;
  int busy_timeout_ms = 0;
  bool read_only = false;  // opened read-only: the file or folder was not writable
};

// How the store's writes fare (docs/STORAGE.md, "Errors"). Writes are
// failing from the first write call that meets an I/O error — a full disk
// (SQLite's SQLITE_FULL, or less free space than a sweep's reserve), a
// read-only file or folder, an error of the device — until a write
// succeeds again with the reserve free. A refusal of the caller's input
// (a big sweep on a disk with room, an unknown id) is no failure of writes.
struct WriteHealth {
  bool failing = false;
  std::string error;          // the first failed write's message
  std::int64_t since_ms = 0;  // when writes began failing (Unix ms)
  std::int64_t failed = 0;    // write calls failed since
};

class ExperimentStore {
 public:
  // Opens or creates the database at `path` (its folder too), switches it to
  // WAL, and applies the schema migrations it lacks. A database written by a
  // newer vigil (a schema version this code does not know) is refused. A
  // file or folder that is not writable is opened read-only (Settings says
  // so): reads work, writes fail until it is writable, and then the store
  // opens it again by itself. Every write first checks that the file and
  // its folder are writable; CreateSweep also that the disk has room for
  // the sweep (docs/STORAGE.md, "Errors").
  static Result<std::unique_ptr<ExperimentStore>> Open(const std::string& path);
  // The schema version this code creates and understands.
  static int LatestSchemaVersion();

  ~ExperimentStore();
  ExperimentStore(const ExperimentStore&) = delete;
  ExperimentStore& operator=(const ExperimentStore&) = delete;

  // Stores the sweep and its trials 0..total_trials-1, queued, in one
  // durable transaction of three rows whatever the count; returns the
  // sweep id. On any failure, or when `gave_up` (asked first) says the
  // caller went away, nothing is stored. (A sweep that a vigild of schema 4
  // or earlier left half-stored, without its counts, the next Open removes.)
  Result<std::int64_t> CreateSweep(const std::string& name, const std::string& spec_json,
                                   std::int64_t total_trials, bool record_telemetry, std::int64_t now_ms,
                                   const std::function<bool()>& gave_up = {});

  // Registers a worker under `roster`'s limits (see WorkerRoster): first
  // forgets the workers silent for longer than forget_after_ms, then
  // refuses (ResourceExhausted, nothing stored) when max_workers workers
  // heard from since then have not left.
  Result<std::int64_t> RegisterWorker(const std::string& name, const std::string& host, int threads,
                                      std::int64_t now_ms, const WorkerRoster& roster = {});
  Status TouchWorker(std::int64_t worker_id, std::int64_t now_ms);  // NotFound if unknown
  // The worker says it exits: it is listed as left from now on (until it
  // calls anything else), and forgotten at once if it never held a lease.
  // Its leases are not touched (it releases them first). NotFound if unknown.
  Status Leave(std::int64_t worker_id, std::int64_t now_ms);

  // Returns expired leases to the queue (or fails their trials for good
  // once they have had max_attempts leases; 0 means no limit), then leases
  // up to max_trials queued trials of queued or running sweeps (oldest
  // sweep first, lowest index first) to the worker until now_ms + lease_ms.
  // A trial whose own error this worker reported goes to it again only when
  // no other trial is queued (another worker should confirm the error).
  // Empty when nothing is queued, and when the worker is paused for its
  // environment errors (paused_until_ms > now_ms): then `paused`, if given,
  // gets its health, which says why and until when. `gave_up`, asked just
  // before the commit, says whether the caller went away meanwhile (its
  // deadline passed while the claim waited for the store): then the claim
  // rolls back and leases nothing (Status::Cancelled).
  Result<std::vector<Lease>> Claim(std::int64_t worker_id, int max_trials, std::int64_t lease_ms,
                                   std::int64_t now_ms, int max_attempts = 0, WorkerHealth* paused = nullptr,
                                   const std::function<bool()>& gave_up = {});

  // Extends the leases in `held` that this worker still holds to now_ms +
  // lease_ms (a lease whose time ran out still counts until the next Claim
  // returns it to the queue); returns the others — expired, re-leased, done,
  // released or cancelled — which the worker should drop.
  Result<std::vector<Lease>> Heartbeat(std::int64_t worker_id, const std::vector<Lease>& held,
                                       std::int64_t lease_ms, std::int64_t now_ms);

  // Stores results, one transaction for the batch, one status per outcome
  // in order. A trial that is not done yet takes the result of a worker it
  // was leased to: its holder (also once the lease's time ran out, until
  // the next Claim returns it to the queue), or a worker whose lease of it
  // expired or was ended by a cancel — trials are deterministic, so a late
  // result is as good as any — even after its sweep was cancelled. From
  // any other worker it is refused (kNotHolder); one never leased to anyone
  // is kUnknown. A worker with a result stored (or already stored) is
  // healthy again: its errors in a row and its pause end.
  Result<std::vector<ReportStatus>> Report(std::int64_t worker_id, const std::vector<TrialOutcome>& outcomes,
                                           std::int64_t now_ms);

  // A trial this worker holds failed by its own fault (its parameters cannot
  // run): it is queued again, or failed for good once a second, different
  // worker reports an error for it or it has had max_attempts leases. A
  // trial the worker does not hold only gets last_error (unless done); its
  // state is not touched.
  Status Fail(std::int64_t worker_id, std::int64_t sweep_id, std::int64_t index, const std::string& error,
              int max_attempts, std::int64_t now_ms);

  // Gives back leases this worker holds without running them: queued again,
  // and the lease is not counted as an attempt. Others are ignored.
  Status Release(std::int64_t worker_id, const std::vector<Lease>& leases);

  // The worker could not run these leases for a reason of its own (an
  // environment error: a missing map, a map hash it cannot match, a failed
  // fetch, no memory). They are released as by Release — never a failure or
  // an attempt of the trials — and the error is counted against the worker
  // (errors, recent_errors, last_error); with recent_errors at or past
  // policy.pause_after, Claim gives it nothing until the pause ends. No
  // leases is fine: an error that cost no trial (a result refused for its
  // map hash). Returns the worker's health after it.
  Result<WorkerHealth> ReportWorkerError(std::int64_t worker_id, const std::vector<Lease>& leases,
                                         const std::string& error, const WorkerErrorPolicy& policy,
                                         std::int64_t now_ms);

  // Stops handing out the sweep's trials and returns how many are done. A
  // queued or running sweep becomes cancelled; its leased trials return to
  // the queue (their workers learn it at the next Heartbeat). Stored results
  // stay. Cancelling a finished sweep changes nothing.
  Result<std::int64_t> Cancel(std::int64_t sweep_id, std::int64_t now_ms);

  Result<SweepInfo> GetSweep(std::int64_t sweep_id, SweepView view = SweepView::kBasic);
  Result<std::vector<SweepInfo>> ListSweeps();  // by id, without specs
  // Only the state: one row read, however big the sweep's spec (NotFound if
  // there is no such sweep).
  Result<SweepState> StateOf(std::int64_t sweep_id);

  // The done trials' rows, in index order.
  Result<std::vector<TrialRow>> Results(std::int64_t sweep_id);
  // Calls `line` with each done trial's CSV line in index order until it
  // returns false. The lines are read in chunks of at most 1,024 lines and
  // about 1 MiB (at least one line, however long),
  // so an export holds a bounded number of bytes whatever the rows hold.
  // The store is not locked
  // while `line` runs, so it may call the store; a trial that becomes done
  // during the export may or may not be included.
  Status ForEachCsvLine(std::int64_t sweep_id, const std::function<bool(const std::string& line)>& line);
  Result<TrialState> GetTrial(std::int64_t sweep_id, std::int64_t index);
  // Every trial of the sweep in index order: state, holder and outcome.
  Result<std::vector<TrialSummary>> ListTrials(std::int64_t sweep_id);
  // Trials first..end-1 of it (end past the sweep's total reads to its
  // end): a read of the rows and ranges in that window only, so a page of
  // a 10^7-trial sweep costs what the page holds.
  Result<std::vector<TrialSummary>> ListTrials(std::int64_t sweep_id, std::int64_t first, std::int64_t end);
  // The first of the sweep's trials never leased (next_idx): every trial
  // from it on is queued, held by no one and has no row.
  Result<std::int64_t> NeverLeasedFrom(std::int64_t sweep_id);
  // The `limit` most recently heard workers heard at or after
  // heard_since_ms, most recent first.
  Result<std::vector<WorkerRecord>> ListWorkers(int limit, std::int64_t heard_since_ms = 0);

  StoreStats Stats();
  Result<StoreSettings> Settings();

  // How writes fare now (WriteHealth).
  WriteHealth Writes();
  // Called when writes begin failing and when they succeed again, once
  // each, with the store locked: it must not call the store.
  void OnWritesChange(std::function<void(const WriteHealth&)> observer);
  // While writes are failing, tries one write that changes no content (a
  // row rewritten with its own values), so that health can see the disk
  // mend without waiting for a client's write; does nothing otherwise.
  void ProbeWrites();

  // Trials in each phase over every sweep, and the workers heard from
  // (registered, claimed or heartbeated) at or after since_ms: for /metrics.
  struct Totals {
    std::int64_t queued = 0, leased = 0, done = 0, failed = 0;
    std::int64_t workers_seen = 0;
    std::int64_t workers_unhealthy = 0;  // of those, the ones with recent_errors > 0
  };
  Result<Totals> CountTotals(std::int64_t since_ms);

  // What a fair share of the queue is made of: the trials queued in the
  // sweeps claims serve, this worker's threads, and those of the other
  // workers that hold leases (at least 1 each; NotFound for an unknown
  // worker).
  struct QueueShare {
    std::int64_t queued = 0, own_threads = 0, other_threads = 0;
  };
  Result<QueueShare> ShareOf(std::int64_t worker_id);

 private:
  struct Rep;
  explicit ExperimentStore(std::unique_ptr<Rep> rep);
  std::unique_ptr<Rep> rep_;
};

}  // namespace vigil
