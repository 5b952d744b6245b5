// MapCache: the maps vigild runs, each loaded from the catalog once and
// kept, with the very bytes it was built from, until vigild stops. What is
// hashed (MapSha256), run (replays, worlds) and sent to workers
// (GetMapBundle) is therefore one and the same copy, even if the files
// change on disk meanwhile. Each map is built once: calls that come while
// it is being built wait for it. A load that fails is not kept, so a map
// fixed on disk loads at the next call. Thread-safe.
#pragma once

#include <atomic>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "catalog/map_catalog.h"
#include "core/map_bundle.h"
#include "core/map_file_set.h"
#include "core/status.h"

namespace vigil::server {

class MapCache {
 public:
  struct Entry {
    std::shared_ptr<const MapFileSet> files;
    std::shared_ptr<const MapBundle> bundle;
  };

  // `catalog` must outlive the cache.
  explicit MapCache(const MapCatalog& catalog) : catalog_(catalog) {}

  // The map `name`, read and built at its first successful call.
  Result<Entry> Load(const std::string& name);
  // How many times a map was read and built (for tests).
  int builds() const { return builds_.load(); }

 private:
  const MapCatalog& catalog_;
  std::mutex mu_;
  std::map<std::string, Entry> maps_;
  std::map<std::string, std::shared_future<Result<Entry>>> loading_;  // being built now, by its first caller
  std::atomic<int> builds_{0};
};

}  // namespace vigil::server
