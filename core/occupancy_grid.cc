#include "core/occupancy_grid.h"

namespace vigil {

OccupancyGrid::OccupancyGrid(int width, int height, double resolution,
                             Point origin)
    : width_(width),
      height_(height),
      resolution_(resolution),
      origin_(origin),
      occ_(static_cast<std::size_t>(width) * height, 0) {}

int OccupancyGrid::free_cell_count() const {
  int n = 0;
  for (auto o : occ_) n += (o == 0);
  return n;
}

}  // namespace vigil
