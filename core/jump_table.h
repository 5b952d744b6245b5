// JumpTable: for every cell and each of the 8 directions, how far a
// jump-point scan from that cell travels before it meets a jump point or a
// wall (JPS+, Rabin 2015). The planner's jump-point search then takes a
// table look-up instead of a scan cell by cell, which would make long
// detours (a goal two metres away behind a wall, reached through a door
// twenty metres off) cost a quarter of a millisecond each.
//
// The table ignores the goal: a scan that would pass the goal is cut short by
// the planner, which knows where the goal lies on the ray (see
// path_planner.cc). Jump points are those of the no-corner-cutting variant
// described there.
//
//   entry  > 0 : the scan's first jump point is that many steps away
//   entry <= 0 : no jump point; -entry free cells, then a wall (or the edge)
//
// Built once per map (8 passes over the grid), immutable, shared by every
// planner of every thread; 16 bytes per cell.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/occupancy_grid.h"

namespace vigil {

class JumpTable {
 public:
  // The 8 directions, straight ones first.
  static constexpr std::array<Cell, 8> kDirections{{{1, 0}, {-1, 0}, {0, 1}, {0, -1},
                                                    {1, 1}, {1, -1}, {-1, 1}, {-1, -1}}};
  static int DirectionIndex(int dx, int dy);

  explicit JumpTable(const OccupancyGrid& grid);

  int distance(int direction, int cell_index) const {
    return table_[static_cast<std::size_t>(direction) * cells_ + cell_index];
  }
  int cell_count() const { return cells_; }

 private:
  int cells_;
  std::vector<std::int16_t> table_;  // direction-major
};

}  // namespace vigil
