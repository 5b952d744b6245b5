// LeaseBook: the worker's record of the trials it holds, one place per trial
// from its claim to its acknowledgement, so that what a heartbeat extends,
// drops or stops is read from one book instead of parallel containers.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/sweep_spec.h"
#include "core/trial_control.h"

namespace vigil::worker {

using TrialKey = std::pair<std::int64_t, std::int64_t>;  // (sweep_id, index)

// A lease: a trial and the attempt of it vigild leased. Attempt 0 in a
// heartbeat's answer (a server that does not send it) matches any attempt.
struct Lease {
  std::int64_t sweep_id = 0;
  std::int64_t index = 0;
  int attempt = 0;
};

// A trial claimed and not started: its lease, whether it streams from its
// first step, and the plan of its sweep, which gives its parameters.
struct QueuedTrial {
  std::int64_t sweep_id = 0;
  std::int64_t index = 0;
  int attempt = 0;
  bool send_telemetry = false;
  std::shared_ptr<const SweepPlan> plan;
};

// A trial started and not finished.
struct RunningTrial {
  int attempt = 0;  // the lease heartbeats hold: the one it started with, or a later one
  std::shared_ptr<std::atomic<bool>> watched;  // its telemetry sink reads it each step
  std::shared_ptr<TrialControl> control;       // stops it between steps; how far it got
  bool bare = false;       // running without a telemetry sink (nobody watched it when it started)
  bool cancelled = false;  // its sweep was cancelled (its stop is not for a watch)
};

// A running trial and how far it has got.
struct TrialProgress {
  std::int64_t sweep_id = 0;
  std::int64_t index = 0;
  int steps_done = 0;
};

// A LeaseBook holds every trial of one worker in one of four states:
// queued (claimed, not started, in claim order), running, unreported
// (finished, its result not yet acknowledged) or faulty (to be given back
// for an error of the worker's own). All four are held: Held() is what a
// heartbeat extends. A trial claimed again while the book holds it keeps
// its place and takes the new attempt, so that heartbeats extend the lease
// vigild knows. A heartbeat's answer drops lost queued trials, stops running
// trials whose sweep was cancelled, and marks watched running trials (a bare
// one is stopped so that it runs again with its sink).
//
// Not thread-safe: the worker calls it with its mutex held. The atomics of
// a RunningTrial are shared with the thread that runs it.
class LeaseBook {
 public:
  // Queues a claim's trials; returns how many were not held already.
  int Add(std::vector<QueuedTrial> trials);

  std::size_t queued() const { return queue_.size(); }
  std::size_t running() const { return running_.size(); }
  bool has_faulty() const { return !faulty_.empty(); }

  // Starts the first queued trial into *trial (false when none is queued).
  // It is watched if its claim said so or the latest heartbeat named it;
  // its control starts stopped if `stop` (a worker stopping at once).
  bool Start(bool stop, QueuedTrial* trial, RunningTrial* record);
  // The trial ended (run, failed or stopped); returns its record.
  RunningTrial Finish(const TrialKey& key);
  // Whether it runs bare; a bare run that ended stopped runs again with
  // its sink only if it is watched and its sweep was not cancelled.
  void SetBare(const TrialKey& key, bool bare);
  bool cancelled(const TrialKey& key) const;

  // A finished trial whose result waits to be acknowledged; then
  // acknowledged (or given up on), which ends its hold.
  void Unreported(const TrialKey& key, int attempt);
  void Acknowledged(const std::vector<TrialKey>& keys);

  // A stopping worker puts back a trial it started and could not run.
  void Requeue(QueuedTrial trial);
  // Takes every queued trial (to give them back).
  std::vector<Lease> TakeQueued();
  std::vector<Lease> RunningLeases() const;

  // An error of the worker's own met by `key` (attempt `attempt`): it and
  // every queued trial (they would most likely meet it too) wait to be given
  // back with `error`.
  void Fault(const TrialKey& key, int attempt, const std::string& error);
  std::vector<Lease> TakeFaulty(std::string* error);

  // Queued, running, unreported and faulty: what a heartbeat extends.
  std::vector<Lease> Held() const;
  // A heartbeat's answer. DropLost returns how many queued trials it dropped.
  std::int64_t DropLost(const std::vector<Lease>& lost);
  void Cancel(const std::vector<Lease>& cancelled);
  void Watch(const std::vector<Lease>& watched);

  // Stops every running trial at its next step.
  void StopAll();
  std::vector<TrialProgress> Progress() const;  // in (sweep, index) order

 private:
  std::deque<QueuedTrial> queue_;
  std::map<TrialKey, RunningTrial> running_;
  std::map<TrialKey, int> unreported_;  // -> attempt
  std::set<TrialKey> watched_;          // from the latest heartbeat
  std::vector<Lease> faulty_;
  std::string faulty_error_;
};

}  // namespace vigil::worker
