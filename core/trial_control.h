// TrialControl: the one channel between a running trial and the thread that
// started it.
//
// A trial runs for as many steps as its parameters say, which a hostile or
// careless spec can make hours. The worker must be able to stop it when its
// sweep is cancelled, and to say how far it got. Both go through two relaxed
// atomics that the trial touches once per step, between steps: a stop asked
// for at step t takes effect before step t+1 begins, and never changes what
// the trial computed up to then (a trial that is not stopped is bit for bit
// the same with or without a control).
//
//   worker thread                     trial (RunTrial)
//   ─────────────                     ────────────────
//   control.stop = true  ──────────▶  checked after each step: return Cancelled
//   control.steps_done   ◀──────────  the last step completed
#pragma once

#include <atomic>

namespace vigil {

struct TrialControl {
  std::atomic<bool> stop{false};
  std::atomic<int> steps_done{0};
};

}  // namespace vigil
