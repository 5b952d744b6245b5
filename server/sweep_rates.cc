// A rate from samples of the done count rather than from result arrival
// times: the count is what every caller already reads, so the rate costs
// no work on the result path, and two samples are always kept so that a
// sweep polled less than every 10 s still gets a rate.
#include "server/sweep_rates.h"

namespace vigil::server {

double SweepRates::Rate(const SweepInfo& s, std::int64_t now) {
  std::lock_guard lock(mu_);
  auto& q = samples_[s.id];
  q.emplace_back(now, s.done);
  while (q.size() > 2 && now - q.front().first > 10000) q.pop_front();
  const auto& [t0, d0] = q.front();
  return now > t0 ? 1000.0 * (s.done - d0) / (now - t0) : 0.0;
}

}  // namespace vigil::server
