#include "core/free_space.h"

namespace vigil {

FreeSpace::FreeSpace(const OccupancyGrid& grid)
    : grid_(&grid), label_(grid.cell_count(), -1) {
  const int w = grid.width(), h = grid.height();
  const auto& occ = grid.occupancy();
  std::vector<int> stack;
  for (int start = 0; start < grid.cell_count(); ++start) {
    if (occ[start] || label_[start] >= 0) continue;
    const int id = count_++;
    int size = 0;
    label_[start] = id;
    stack.push_back(start);
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      ++size;
      const int x = i % w, y = i / w;
      const int nb[4] = {x > 0 ? i - 1 : -1, x < w - 1 ? i + 1 : -1, y > 0 ? i - w : -1,
                         y < h - 1 ? i + w : -1};
      for (int j : nb) {
        if (j >= 0 && !occ[j] && label_[j] < 0) {
          label_[j] = id;
          stack.push_back(j);
        }
      }
    }
    size_.push_back(size);
  }
}

}  // namespace vigil
