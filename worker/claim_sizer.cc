// The mean weighs the latest trial by a tenth, so the speed follows a sweep
// whose trials change length without jumping at one slow trial.
#include "worker/claim_sizer.h"

#include <algorithm>

namespace vigil::worker {

void ClaimSizer::Ran(double seconds) {
  trial_seconds_ = trial_seconds_ > 0 ? 0.9 * trial_seconds_ + 0.1 * seconds : seconds;
}

double ClaimSizer::TrialsPerSecond() const { return trial_seconds_ > 0 ? threads_ / trial_seconds_ : 0; }

std::size_t ClaimSizer::LowWater() const {
  const double rate = TrialsPerSecond();
  const auto threads = static_cast<std::size_t>(threads_);
  if (queue_ahead_.count() <= 0 || rate <= 0) return threads;
  const double half = rate * static_cast<double>(queue_ahead_.count()) / 2000.0;
  return std::max(threads, static_cast<std::size_t>(std::min(half, 10000.0)));
}

int ClaimSizer::ClaimSize(std::size_t queued) const {
  const double rate = TrialsPerSecond();
  if (queue_ahead_.count() <= 0 || rate <= 0) return batch_;
  const double ahead = rate * static_cast<double>(queue_ahead_.count()) / 1000.0;
  const double want = std::min(ahead, 10000.0) - static_cast<double>(queued);
  return std::clamp(static_cast<int>(want), batch_, 10000);
}

}  // namespace vigil::worker
