// ResultOutbox: finished trials waiting to be reported, sent in batches
// (worker.cc, "Why batch results").
#pragma once

#include <chrono>
#include <cstddef>
#include <vector>

#include "vigil/v1/vigil.pb.h"
#include "worker/lease_book.h"

namespace vigil::worker {

// A ResultOutbox holds results and failures in the order they finished. It
// is due when it holds `report_every` entries, or its oldest has waited
// `interval`, or the worker is flushing it on its way out. Take() moves out
// one report's worth (at most report_every, results first) and names their
// trials: when vigild answers that report (or the worker gives up on it),
// those trials are acknowledged in the LeaseBook, and heartbeats stop
// extending their leases.
// A report refused is not put back: its leases expire and the trials run
// again elsewhere.
//
// Not thread-safe: the worker calls it with its mutex held.
class ResultOutbox {
 public:
  using Clock = std::chrono::steady_clock;
  ResultOutbox(int report_every, std::chrono::milliseconds interval)
      : report_every_(static_cast<std::size_t>(report_every < 1 ? 1 : report_every)), interval_(interval) {}

  // Adds an entry; true when the reporter should look again (the outbox
  // was empty, so it waits without a timeout, or it is now full).
  bool Add(v1::TrialResult result, Clock::time_point now);
  bool Add(v1::TrialFailure failure, Clock::time_point now);

  std::size_t size() const { return results_.size() + failures_.size(); }
  bool Due(Clock::time_point now, bool flushing) const;
  // When the oldest entry's interval ends (meaningful while not empty).
  Clock::time_point due_at() const { return oldest_ + interval_; }

  // Moves one report's worth into `req`; returns their trials.
  std::vector<TrialKey> Take(v1::ReportResultsRequest* req);

 private:
  bool Added() const;

  const std::size_t report_every_;
  const std::chrono::milliseconds interval_;
  std::vector<v1::TrialResult> results_;
  std::vector<v1::TrialFailure> failures_;
  Clock::time_point oldest_;  // when the oldest entry arrived
};

}  // namespace vigil::worker
