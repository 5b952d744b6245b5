// FreeSpace: which free cells can reach which, by flood fill.
//
// Robots move on the 8-connected grid but never cut a corner past an
// occupied cell, so a diagonal step is only allowed where both orthogonal
// cells are free, and the cells a robot can reach are exactly the
// 4-connected component of its cell. Labelling the components once per map
// turns every "can a robot get from a to b?" into one comparison, which is
// how the planner refuses unreachable goals without searching.
#pragma once

#include <cstdint>
#include <vector>

#include "core/occupancy_grid.h"

namespace vigil {

class FreeSpace {
 public:
  explicit FreeSpace(const OccupancyGrid& grid);

  // Component id of a free cell; -1 for occupied or outside cells.
  int component(Cell c) const { return grid_->contains(c) ? label_[grid_->index(c)] : -1; }
  bool connected(Cell a, Cell b) const {
    const int ca = component(a);
    return ca >= 0 && ca == component(b);
  }
  int component_count() const { return count_; }
  int component_size(int id) const { return size_[id]; }

 private:
  const OccupancyGrid* grid_;
  std::vector<std::int32_t> label_;
  std::vector<int> size_;
  int count_ = 0;
};

}  // namespace vigil
