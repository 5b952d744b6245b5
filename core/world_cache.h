// WorldCache: one TrialWorld per (map, source, physics) per process, shared
// by every thread that runs trials of it. Maps come from a loader the
// caller supplies (a MapCatalog in practice), or as a bundle the caller
// already holds (a worker, whose maps are pinned to content hashes), so the
// core stays free of I/O. A map is its name and content hash: a bundle of
// the same name with other bytes gets worlds of its own.
#pragma once

#include <functional>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>

#include "core/map_bundle.h"
#include "core/signal_map.h"
#include "core/status.h"
#include "core/trial_params.h"
#include "core/trial_world.h"

namespace vigil {

//
// It keeps at most `max_worlds` worlds (0: no bound), the least recently
// used dropped first with their signal maps: a world is megabytes (a
// signal map and every edge's route), and a process that serves sweeps
// with many sources or signal models would otherwise keep one per
// combination it was ever asked for. A dropped world still held by a
// caller lives until that caller lets it go.
class WorldCache {
 public:
  using Loader = std::function<Result<std::shared_ptr<const MapBundle>>(const std::string& map)>;
  explicit WorldCache(Loader loader, std::size_t max_worlds = 0)
      : loader_(std::move(loader)), max_worlds_(max_worlds) {}

  // The world for params.map / params.source (a source name, or X,Y in
  // metres) with params' signal model and visit radius. The map is loaded
  // once; a load that fails is not kept, so a map fixed (or fetched) later
  // loads at the next call. Thread-safe.
  Result<std::shared_ptr<const TrialWorld>> Get(const TrialParams& params);
  // The same on `bundle` (params.map is not looked up).
  Result<std::shared_ptr<const TrialWorld>> Get(const std::shared_ptr<const MapBundle>& bundle,
                                                const TrialParams& params);
  // How many worlds it holds.
  std::size_t size();

 private:
  using Key = std::tuple<std::string, std::string, double, double, double, double>;
  struct Kept {
    std::shared_ptr<const TrialWorld> world;
    std::uint64_t used = 0;  // when last asked for, in Gets
  };
  Loader loader_;
  const std::size_t max_worlds_;
  std::uint64_t gets_ = 0;
  std::mutex mu_;
  Result<std::shared_ptr<const TrialWorld>> GetLocked(const std::shared_ptr<const MapBundle>& bundle,
                                                      const TrialParams& params);
  std::map<std::string, std::shared_ptr<const MapBundle>> bundles_;
  std::map<Key, Kept> worlds_;
  // Replaced by a new one when worlds are dropped, so that their signal
  // maps go with them (the worlds kept hold theirs).
  std::unique_ptr<SignalMapCache> signals_ = std::make_unique<SignalMapCache>();
};

// Parses "X,Y" (metres); false when `text` is not of that form.
bool ParsePoint(const std::string& text, Point& out);

}  // namespace vigil
