#include "server/claim_waits.h"

namespace vigil::server {

std::uint64_t ClaimWaits::Generation() {
  std::lock_guard lock(mu_);
  return generation_;
}

ClaimWaits::End ClaimWaits::Wait(std::uint64_t generation, std::chrono::steady_clock::time_point until) {
  std::unique_lock lock(mu_);
  if (stopped_) return End::kRefused;
  if (generation_ != generation) return End::kQueued;
  if (waiting_ >= max_waiting_) return End::kRefused;
  ++waiting_;
  cv_.wait_until(lock, until, [&] { return stopped_ || generation_ != generation; });
  --waiting_;
  if (stopped_) return End::kRefused;
  return generation_ != generation ? End::kQueued : End::kTimedOut;
}

void ClaimWaits::Notify() {
  {
    std::lock_guard lock(mu_);
    ++generation_;
  }
  cv_.notify_all();
}

void ClaimWaits::Stop() {
  {
    std::lock_guard lock(mu_);
    stopped_ = true;
  }
  cv_.notify_all();
}

int ClaimWaits::waiting() {
  std::lock_guard lock(mu_);
  return waiting_;
}

}  // namespace vigil::server
