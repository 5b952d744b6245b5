// MapBundle: everything a trial needs to know about a place — the occupancy
// grid, the patrol graph on it, and the named emitter positions.
//
// A bundle is only ever built through AssembleMapBundle, which checks that
// the three parts fit together (same image size and resolution; every patrol
// node on a free cell that every other node can reach; a connected graph;
// every source on a free, reachable cell). A bundle that exists is valid, so
// nothing downstream re-checks. Bundles are immutable and shared by pointer:
// a process loads a map once and every trial of it reads the same copy.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/free_space.h"
#include "core/jump_table.h"
#include "core/occupancy_grid.h"
#include "core/patrol_graph.h"
#include "core/status.h"

namespace vigil {

struct SignalSource {
  std::string name;
  Point position;  // world metres, as given
  Cell cell;       // the cell that holds it; the signal is computed from its centre
  std::string note;
};

// Where the parts came from, for messages and for `vigil maps`.
struct MapFiles {
  std::string scenario;  // empty for a bare YAML + graph
  std::string yaml;
  std::string image;
  std::string graph;
};

// A source as read from a scenario file; `where` locates it for errors
// ("maps/office.json: /sources/1").
struct SourceSpec {
  std::string name;
  Point position;
  std::string note;
  std::string where;
};

class MapBundle;

// Builds a bundle from its parsed parts and checks that they fit together
// (see the file comment). `sha256` is the content hash of the files the
// parts were parsed from (MapContentSha256 in core/map_files.h), kept for
// the trial table; "" when the parts were not read from files (tests).
Result<std::shared_ptr<const MapBundle>> AssembleMapBundle(std::string name, std::string description,
                                                           MapFiles files, OccupancyGrid grid,
                                                           PatrolGraph graph, std::vector<SourceSpec> sources,
                                                           std::string sha256 = "");

class MapBundle {
 public:
  const std::string& name() const { return name_; }
  const std::string& description() const { return description_; }
  const MapFiles& files() const { return files_; }
  const OccupancyGrid& grid() const { return grid_; }
  const PatrolGraph& graph() const { return graph_; }
  const FreeSpace& free_space() const { return *free_space_; }
  const JumpTable& jump_table() const { return *jump_table_; }
  const std::vector<SignalSource>& sources() const { return sources_; }
  // The lowercase hex SHA-256 of the map's files (core/map_files.h says
  // over what, in which order); every trial result records it.
  const std::string& sha256() const { return sha256_; }

  // Null when the bundle has no source of that name.
  const SignalSource* FindSource(const std::string& name) const;

  // Checks an ad-hoc source position (`--source X,Y`) as a scenario's
  // sources are checked; `what` names it in the error.
  Result<SignalSource> MakeSource(const std::string& name, Point p, const std::string& what) const;

 private:
  friend Result<std::shared_ptr<const MapBundle>> AssembleMapBundle(std::string, std::string, MapFiles,
                                                                    OccupancyGrid, PatrolGraph,
                                                                    std::vector<SourceSpec>, std::string);
  MapBundle() = default;

  std::string name_;
  std::string description_;
  MapFiles files_;
  OccupancyGrid grid_;
  PatrolGraph graph_;
  std::unique_ptr<FreeSpace> free_space_;  // points into grid_: the bundle never moves
  std::unique_ptr<JumpTable> jump_table_;
  std::vector<SignalSource> sources_;
  std::string sha256_;
};

}  // namespace vigil
