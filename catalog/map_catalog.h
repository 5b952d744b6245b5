// MapCatalog: finds maps by name on a search path and loads them from disk.
//
// It reads files, so it lives outside core/ (folder catalog/, library
// vigil_catalog, which links vigil_core; core links nothing of it): it
// finds and reads a map's files, and BuildMapBundle (core/map_file_set.h)
// makes the bundle from their bytes — the same code a worker runs on a copy
// fetched from vigild — so the simulation itself never does I/O. A map is named by its file stem and
// looked up, folder by folder along the path, in the folder itself and in
// its subfolders one level down:
//
//   1. NAME.json — a scenario: it names an occupancy YAML and a graph file
//      (bare file names, looked up next to the scenario and then on the
//      path) and lists the emitter sources;
//   2. otherwise NAME.yaml with NAME.graph beside it — a bare map with no
//      named sources (use --source X,Y).
//
// A scenario anywhere on the path wins over a bare map, so the project's
// maps/cumberland.json adds sources to patrolling_sim's Cumberland files
// wherever those live. Names are plain words ([A-Za-z0-9_.-], no path
// separators), so a name can never reach outside the path.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/map_bundle.h"
#include "core/map_file_set.h"
#include "core/status.h"

namespace vigil {

class MapCatalog {
 public:
  explicit MapCatalog(std::vector<std::string> search_path);

  // --map-path folders first, then VIGIL_MAP_PATH (colon-separated), then
  // the project's own maps/ folder.
  static std::vector<std::string> StandardSearchPath(const std::vector<std::string>& cli_dirs);

  const std::vector<std::string>& search_path() const { return path_; }

  // Every map name the path offers, sorted, each once.
  std::vector<std::string> ListNames() const;

  // Reads, parses and validates the map; errors name the file and line.
  Result<std::shared_ptr<const MapBundle>> Load(const std::string& name) const;

  // Finds and reads the map's files without checking more of them than it
  // needs to find the others (the scenario's file names, the YAML's image);
  // `where`, when given, gets their paths. Load() is BuildMapBundle of this.
  Result<MapFileSet> ReadFiles(const std::string& name, MapFiles* where = nullptr) const;

 private:
  std::vector<std::string> path_;
};

// IsValidMapName (core/map_file_set.h) says which names it accepts.

// A whole file's bytes; IoError naming the path ("cannot open: ...").
Result<std::string> ReadFileBytes(const std::string& path);

}  // namespace vigil
