#include "core/occupancy_grid.h"

#include <cmath>

namespace vigil {

OccupancyGrid::OccupancyGrid(int width, int height, double resolution,
                             Point origin)
    : width_(width),
      height_(height),
      resolution_(resolution),
      origin_(origin),
      occ_(static_cast<std::size_t>(width) * height, 0) {}

Cell OccupancyGrid::cell_of(Point p) const {
  // Clamp before converting: a NaN, infinite or huge coordinate must give a
  // cell outside the grid, not undefined behaviour.
  auto axis = [](double v, int size) {
    if (!(v >= -1.0)) return -1;  // also NaN
    if (v > size) return size;
    return static_cast<int>(std::floor(v));
  };
  return {axis((p.x - origin_.x) / resolution_, width_),
          axis((p.y - origin_.y) / resolution_, height_)};
}

int OccupancyGrid::free_cell_count() const {
  int n = 0;
  for (auto o : occ_) n += (o == 0);
  return n;
}

}  // namespace vigil
