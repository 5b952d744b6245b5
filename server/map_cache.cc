// A map is read and built outside the lock (a big map takes a while), once:
// the first call for it builds it, and the calls that arrive meanwhile wait
// for that build and get its result rather than build their own: thirty-two
// workers claiming together at the start of a sweep would otherwise make
// thirty-two builds of the same map (its jump table, free space...), a
// second of vigild's CPU on 2 cores before the first trial is served.
#include "server/map_cache.h"

#include <utility>

namespace vigil::server {

Result<MapCache::Entry> MapCache::Load(const std::string& name) {
  std::promise<Result<Entry>> mine;
  {
    std::unique_lock lock(mu_);
    if (auto it = maps_.find(name); it != maps_.end()) return it->second;
    if (auto it = loading_.find(name); it != loading_.end()) {
      std::shared_future<Result<Entry>> theirs = it->second;
      lock.unlock();
      return theirs.get();
    }
    loading_.emplace(name, mine.get_future().share());
  }
  // The bundle is built from the bytes kept, so what is hashed, run and
  // sent is one and the same.
  auto build = [&]() -> Result<Entry> {
    ++builds_;
    MapFiles where;
    auto files = catalog_.ReadFiles(name, &where);
    if (!files.ok()) return files.status();
    auto bundle = BuildMapBundle(files.value(), std::move(where));
    if (!bundle.ok()) return bundle.status();
    return Entry{std::make_shared<const MapFileSet>(std::move(files).value()), bundle.value()};
  };
  Result<Entry> loaded = Status::IoError("map " + name + ": not built");
  try {
    loaded = build();
  } catch (const std::exception& e) {  // no memory: the waiters must hear of it too
    loaded = Status::IoError("map " + name + ": " + e.what());
  }
  std::lock_guard lock(mu_);
  if (loaded.ok()) maps_.emplace(name, loaded.value());  // a failure is not kept: the next call tries again
  loading_.erase(name);
  mine.set_value(loaded);
  return loaded;
}

}  // namespace vigil::server
