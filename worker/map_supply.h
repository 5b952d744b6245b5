// MapSupply: the maps a worker runs trials on, each pinned to the content
// hash vigild gives for it (ClaimTrialsResponse.map_sha256), so that a
// worker needs nothing but the server: a map it lacks comes from vigild,
// checked by its hash.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/map_bundle.h"
#include "catalog/map_catalog.h"
#include "core/map_file_set.h"
#include "core/status.h"

namespace vigil::worker {

// Whose fault a map that cannot be had is.
enum class MapFault {
  kNone,
  // The trial's: the map exists nowhere — not on this machine, and vigild
  // has none it can run. Every worker would fail the same way.
  kTrial,
  // This worker's: a fetch that failed, bytes that do not hash to what
  // vigild said, a local copy that does not load, no memory. Another worker
  // may well run the trial.
  kWorker,
};

// Get(name, sha256) returns the bundle whose files hash to `sha256`,
// looking in order in
//  1. this process's memory: a map is loaded once per content hash;
//  2. the local map path (--map-path, VIGIL_MAP_PATH), the operator's
//     override: used when its hash is vigild's. A local copy with another
//     hash is not used silently: a warning names the map, the copy and both
//     hashes (once per map and pair of hashes), and vigild's copy is used;
//  3. the cache folder (--cache-dir), holding maps fetched before, at
//     DIR/NAME/SHA256/: re-hashed at every load (a file there may have been
//     changed or cut short), used when the hash is still `sha256`;
//  4. vigild (the Fetch function), whose files must hash to the hash vigild
//     sent with them and to `sha256`; then they are written to the cache
//     folder (whole, then renamed into place, so a crash never leaves half a
//     map there). A cache that cannot be written is a warning, not an
//     error: the map is in memory and the trials run.
// An empty `sha256` (vigild has no copy it can run) takes the local copy as
// it is, if it loads, and otherwise asks vigild.
//
// Failures are not remembered: the next Get tries again (the server may be
// back, a file fixed). Thread-safe; loads run one at a time, since a map is
// loaded once and then shared.
class MapSupply {
 public:
  // vigild's copy of a map. A NotFound status means vigild has no such map
  // (or none that loads): the trial's fault; any other error the worker's.
  using Fetch = std::function<Result<MapFileSet>(const std::string& name, std::string* sha256)>;

  // `map_path` empty: no local maps; `cache_dir` "": no cache folder.
  MapSupply(std::vector<std::string> map_path, std::string cache_dir, Fetch fetch);

  // `fault` says whose fault an error is (kNone on success).
  Result<std::shared_ptr<const MapBundle>> Get(const std::string& name, const std::string& sha256, MapFault* fault);

  // Where each map came from, for tests: "memory", "local", "cache", "vigild".
  struct Counts {
    int local = 0, cache = 0, fetched = 0, mismatches = 0;
  };
  Counts counts() const;

 private:
  Result<std::shared_ptr<const MapBundle>> Load(const std::string& name, const std::string& sha256, MapFault* fault);
  Result<std::shared_ptr<const MapBundle>> FromCache(const std::string& name, const std::string& sha256);
  void Keep(const MapFileSet& files, const std::string& sha256);

  const MapCatalog local_;
  const bool has_local_;
  const std::string cache_dir_;
  const Fetch fetch_;

  mutable std::mutex mu_;
  std::map<std::pair<std::string, std::string>, std::shared_ptr<const MapBundle>> loaded_;  // (name, sha256)
  std::map<std::string, std::shared_ptr<const MapBundle>> latest_;                          // name -> last loaded
  std::set<std::pair<std::string, std::string>> warned_;  // (name, local hash) mismatches logged
  Counts counts_;
};

}  // namespace vigil::worker
