// ClaimWaits: where a ClaimTrials call that found nothing queued waits for
// trials to be queued, instead of answering empty at once and leaving the
// worker to ask again after its poll interval. An idle worker then starts a
// new sweep's trials when the sweep is stored, not up to a second later
// (a one-second poll by idle workers would cost the paper preset half a
// second at its start, and every small sweep the same).
//
//   claim finds nothing ──► Wait(generation, until) ──► claim again
//                               ▲
//   a sweep stored, trials      │ Notify()
//   given back or requeued ─────┘
//
// The generation is read before the claim, so a Notify() between the claim
// and the wait is not missed. Each waiting call holds one of gRPC's
// threads, so at most max_waiting wait at once; the others answer empty at
// once, as before. Leases that expire are not notified: the next claim
// returns them to the queue, and a worker whose wait ended empty claims
// again at once. Stop() ends every wait for good (vigild shutting down).
// Thread-safe.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace vigil::server {

class ClaimWaits {
 public:
  explicit ClaimWaits(int max_waiting) : max_waiting_(max_waiting) {}
  // The longest a claim waits (ClaimTrialsRequest.wait_ms is capped to it).
  static constexpr int kMaxWaitMs = 5000;

  // Take it before the claim whose emptiness the wait is about.
  std::uint64_t Generation();
  enum class End { kQueued, kTimedOut, kRefused };
  // Waits until a Notify() after `generation` (kQueued: claim again),
  // `until` (kTimedOut) or Stop(). kRefused at once when max_waiting calls
  // are waiting already, and after Stop().
  End Wait(std::uint64_t generation, std::chrono::steady_clock::time_point until);
  // Trials were queued: every waiting call claims again.
  void Notify();
  void Stop();
  int waiting();  // calls in Wait now (for tests and /metrics)

 private:
  const int max_waiting_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
  int waiting_ = 0;
  bool stopped_ = false;
};

}  // namespace vigil::server
