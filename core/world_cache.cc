#include "core/world_cache.h"

#include <algorithm>
#include <charconv>

namespace vigil {

bool ParsePoint(const std::string& text, Point& out) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) return false;
  const char* b = text.data();
  auto [px, ex] = std::from_chars(b, b + comma, out.x);
  auto [py, ey] = std::from_chars(b + comma + 1, b + text.size(), out.y);
  return ex == std::errc() && ey == std::errc() && px == b + comma && py == b + text.size();
}

Result<std::shared_ptr<const TrialWorld>> WorldCache::Get(const TrialParams& p) {
  std::lock_guard lock(mu_);  // building a world takes ~0.1 s, once: a plain lock is enough
  auto b = bundles_.find(p.map);
  if (b == bundles_.end()) {
    Result<std::shared_ptr<const MapBundle>> loaded = loader_(p.map);
    if (!loaded.ok()) return loaded.status();
    b = bundles_.emplace(p.map, std::move(loaded).value()).first;
  }
  return GetLocked(b->second, p);
}

Result<std::shared_ptr<const TrialWorld>> WorldCache::Get(const std::shared_ptr<const MapBundle>& bundle,
                                                          const TrialParams& p) {
  std::lock_guard lock(mu_);
  return GetLocked(bundle, p);
}

std::size_t WorldCache::size() {
  std::lock_guard lock(mu_);
  return worlds_.size();
}

Result<std::shared_ptr<const TrialWorld>> WorldCache::GetLocked(const std::shared_ptr<const MapBundle>& bundle,
                                                                const TrialParams& p) {
  const Key key{bundle->name() + "\n" + bundle->sha256(), p.source, p.tx_power, p.frequency, p.wall_loss,
                p.visit_radius};
  if (auto it = worlds_.find(key); it != worlds_.end()) {
    it->second.used = ++gets_;
    return it->second.world;
  }
  SignalSource source;
  if (p.source.empty()) {
    if (bundle->sources().empty()) return Status::InvalidArgument("source: map '" + p.map + "' names no sources");
    source = bundle->sources().front();
  } else if (const SignalSource* s = bundle->FindSource(p.source)) {
    source = *s;
  } else {
    Point at;
    if (!ParsePoint(p.source, at)) {
      return Status::NotFound("source: map '" + p.map + "' has no source '" + p.source + "'");
    }
    auto made = bundle->MakeSource(p.source, at, "source");
    if (!made.ok()) return made.status();
    source = made.value();
  }
  auto world = TrialWorld::Make(bundle, source, p, signals_.get());
  if (!world.ok()) return world.status();
  if (max_worlds_ > 0 && worlds_.size() >= max_worlds_) {
    while (worlds_.size() >= max_worlds_) {
      worlds_.erase(std::min_element(worlds_.begin(), worlds_.end(), [](const auto& a, const auto& b) {
        return a.second.used < b.second.used;
      }));
    }
    signals_ = std::make_unique<SignalMapCache>();
  }
  worlds_.emplace(key, Kept{world.value(), ++gets_});
  return world.value();
}

}  // namespace vigil
