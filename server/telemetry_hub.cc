// The hub's one design choice is in Publish: a watcher too far behind loses
// its queue at once and stops being a watcher, rather than holding frames
// for ever or silently skipping some (telemetry_hub.h says why). Frames
// are copied to each watcher outside the hub's lock, under the watcher's.
#include "server/telemetry_hub.h"

#include <algorithm>
#include <cstdint>

namespace vigil::server {

std::shared_ptr<TelemetryHub::Subscription> TelemetryHub::Subscribe(Key key) {
  auto s = std::make_shared<Subscription>();
  std::lock_guard lock(mu_);
  subs_[key].push_back(s);
  metrics_.AddWatchers(1);
  return s;
}

void TelemetryHub::Erase(Key key, const std::shared_ptr<Subscription>& s) {
  auto it = subs_.find(key);
  if (it == subs_.end()) return;
  auto& v = it->second;
  const auto before = v.size();
  v.erase(std::remove(v.begin(), v.end(), s), v.end());
  metrics_.AddWatchers(-static_cast<int>(before - v.size()));
  if (v.empty()) subs_.erase(it);
}

void TelemetryHub::Unsubscribe(Key key, const std::shared_ptr<Subscription>& s) {
  std::lock_guard lock(mu_);
  Erase(key, s);
}

void TelemetryHub::Publish(const v1::TelemetryFrame& frame) {
  const Key key{frame.sweep_id(), frame.index()};
  std::vector<std::shared_ptr<Subscription>> targets;
  {
    std::lock_guard lock(mu_);
    auto it = subs_.find(key);
    if (it == subs_.end()) return;
    targets = it->second;
  }
  const std::size_t size = frame.ByteSizeLong();
  for (auto& s : targets) {
    bool overflowed = false;
    {
      std::lock_guard lock(s->mu);
      if (s->overflowed) continue;
      if (s->bytes + size > budget_) {
        // A watcher this far behind is not reading: its queue goes now, and
        // its stream ends saying so, instead of holding the frames for ever.
        s->overflowed = overflowed = true;
        std::deque<v1::TelemetryFrame>().swap(s->frames);
        s->bytes = 0;
      } else {
        s->frames.push_back(frame);
        s->bytes += size;
      }
      if (frame.last()) s->closed = true;
      s->cv.notify_all();
    }
    if (overflowed) {
      // No longer a watcher: if it was the only one, the worker stops
      // sending at its next heartbeat.
      std::lock_guard lock(mu_);
      Erase(key, s);
    }
  }
}

bool TelemetryHub::Watched(Key key) const {
  std::lock_guard lock(mu_);
  return subs_.count(key) > 0;
}

void TelemetryHub::CancelSweep(std::int64_t sweep_id) {
  std::vector<std::shared_ptr<Subscription>> targets;
  {
    std::lock_guard lock(mu_);
    for (auto it = subs_.lower_bound({sweep_id, INT64_MIN}); it != subs_.end() && it->first.first == sweep_id; ++it) {
      targets.insert(targets.end(), it->second.begin(), it->second.end());
    }
  }
  for (auto& s : targets) {
    std::lock_guard lock(s->mu);
    s->cancelled = true;
    s->cv.notify_all();
  }
}

}  // namespace vigil::server
