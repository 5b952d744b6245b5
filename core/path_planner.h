// PathPlanner: shortest paths on the 8-connected grid by A* (with jump-point
// pruning; see path_planner.cc for how and why).
//
// Straight steps cost one cell, diagonal steps sqrt(2) cells, and a diagonal
// step is allowed only when both cells it passes between are free, so a path
// never clips the corner of a wall. The heuristic is the octile distance,
// which is exact on an empty grid and so admissible and consistent: A* returns
// a shortest path, of the same length Dijkstra would find. Among equal f the
// node nearer the goal (smaller h) is expanded first, which keeps the search
// narrow in open rooms.
//
// The planner owns its search buffers and reuses them between queries
// (a generation stamp marks what the current query touched), so a query
// allocates only its result. One planner per thread: it is not thread-safe.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "core/free_space.h"
#include "core/jump_table.h"
#include "core/occupancy_grid.h"

namespace vigil {

struct GridPath {
  enum class Outcome { kFound, kStartBlocked, kGoalBlocked, kUnreachable };
  Outcome outcome = Outcome::kUnreachable;
  std::vector<Cell> cells;  // start first, goal last; empty unless kFound
  double length_cells = 0;  // sum of step costs, in cells
  int expanded = 0;         // nodes taken off the open list (for benchmarks)

  bool found() const { return outcome == Outcome::kFound; }
};

class PathPlanner {
 public:
  // `space` may be null; with it, unreachable goals are refused in O(1).
  // `jumps` is the grid's JumpTable (a MapBundle has one); when null the
  // planner builds its own. Both must outlive the planner.
  explicit PathPlanner(const OccupancyGrid& grid, const FreeSpace* space = nullptr,
                       const JumpTable* jumps = nullptr);

  GridPath Plan(Cell start, Cell goal);
  // The same answer into `out`, whose buffer is reused: a caller that plans
  // again and again allocates nothing once it has grown.
  void Plan(Cell start, Cell goal, GridPath& out);

  // Queries whose octile distance is at least this many cells use jump
  // points, shorter ones plain A*; both return shortest paths. The default,
  // 0, always uses jump points; infinity forces plain A* (tests, benchmarks).
  void set_jps_threshold(double cells) { jps_threshold_ = cells; }

 private:
  struct OpenEntry {
    double f;
    double h;
    std::int32_t index;
  };
  double Heuristic(int index, Cell goal) const;
  void Search(Cell start, Cell goal, GridPath& out);

  const OccupancyGrid* grid_;
  const FreeSpace* space_;
  std::unique_ptr<const JumpTable> own_jumps_;
  const JumpTable* jumps_;
  std::vector<double> g_;
  std::vector<std::int32_t> parent_;
  std::vector<std::uint32_t> seen_;    // == stamp_: g_ and parent_ are this query's
  std::vector<std::uint32_t> closed_;  // == stamp_: expanded in this query
  std::uint32_t stamp_ = 0;
  std::vector<OpenEntry> open_;
  std::vector<std::int32_t> chain_;  // the found path's jump points, goal first
  double jps_threshold_ = 0;
};

// Octile distance in cells: the length of a shortest path with no obstacles.
double OctileDistance(Cell a, Cell b);

}  // namespace vigil
