#include "server/worker_activity.h"

#include <algorithm>

namespace vigil::server {

void WorkerActivity::Stored(std::int64_t worker_id, int count, std::int64_t now_ms) {
  if (count <= 0) return;
  std::lock_guard lock(mu_);
  Worker& w = workers_[worker_id];
  w.done += count;
  w.recent.emplace_back(now_ms, count);
  while (!w.recent.empty() && now_ms - w.recent.front().first > kWindowMs) w.recent.pop_front();
}

WorkerActivity::Figures WorkerActivity::Of(std::int64_t worker_id, std::int64_t now_ms) {
  std::lock_guard lock(mu_);
  auto it = workers_.find(worker_id);
  if (it == workers_.end()) return {};
  Worker& w = it->second;
  while (!w.recent.empty() && now_ms - w.recent.front().first > kWindowMs) w.recent.pop_front();
  Figures f;
  f.done = w.done;
  if (!w.recent.empty()) {
    std::int64_t results = 0;
    for (const auto& [t, n] : w.recent) results += n;
    // A worker that began reporting 2 s ago is rated over those 2 s (at
    // least 1 s), not diluted over the whole window.
    const std::int64_t span = std::clamp<std::int64_t>(now_ms - w.recent.front().first, 1000, kWindowMs);
    f.per_second = 1000.0 * static_cast<double>(results) / static_cast<double>(span);
  }
  return f;
}

}  // namespace vigil::server
