// ClaimSizer: how many trials a worker asks for, and when, from its own
// measured speed, so that the claim for the next trials is off the critical
// path (worker.cc, "Why size claims by speed").
#pragma once

#include <chrono>
#include <cstddef>

namespace vigil::worker {

// A ClaimSizer keeps a running mean of one trial's wall time (0 until a
// trial has run) and turns it into the worker's speed: `threads` trials at
// a time. With a queue_ahead, the worker claims again when fewer trials are
// queued than half of queue_ahead's worth (LowWater), and asks for enough
// to hold a whole queue_ahead's worth (ClaimSize), never fewer than
// `batch`, never more than 10,000. Without one, or before the speed is
// known, it claims `batch` whenever fewer than `threads` trials are queued.
//
// Not thread-safe: the worker calls it with its mutex held.
class ClaimSizer {
 public:
  ClaimSizer(int threads, int batch, std::chrono::milliseconds queue_ahead)
      : threads_(threads), batch_(batch), queue_ahead_(queue_ahead) {}

  // A trial ran to its end in `seconds` of wall time.
  void Ran(double seconds);
  double TrialsPerSecond() const;  // 0: not known yet
  // Below this many queued trials the worker claims more.
  std::size_t LowWater() const;
  // The trials to ask for while `queued` are queued.
  int ClaimSize(std::size_t queued) const;

 private:
  const int threads_;
  const int batch_;
  const std::chrono::milliseconds queue_ahead_;
  double trial_seconds_ = 0;  // a running mean of one trial's wall time; 0: none yet
};

}  // namespace vigil::worker
