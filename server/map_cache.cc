// A map is read and built outside the lock (a big map takes a while), so
// two first calls may both build it; the first to finish is kept and both
// return that one, so every caller sees a single copy.
#include "server/map_cache.h"

#include <utility>

namespace vigil::server {

Result<MapCache::Entry> MapCache::Load(const std::string& name) {
  {
    std::lock_guard lock(mu_);
    if (auto it = maps_.find(name); it != maps_.end()) return it->second;
  }
  // Outside the lock: a big map takes a while. The bundle is built from the
  // bytes kept, so what is hashed, run and sent is one and the same.
  MapFiles where;
  auto files = catalog_.ReadFiles(name, &where);
  if (!files.ok()) return files.status();
  auto bundle = BuildMapBundle(files.value(), std::move(where));
  if (!bundle.ok()) return bundle.status();
  Entry loaded{std::make_shared<const MapFileSet>(std::move(files).value()), bundle.value()};
  std::lock_guard lock(mu_);
  return maps_.try_emplace(name, std::move(loaded)).first->second;
}

}  // namespace vigil::server
