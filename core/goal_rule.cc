#include "core/goal_rule.h"

#include <cmath>

namespace vigil {

Cell ResolveGoal(const OccupancyGrid& grid, const FreeSpace& space, Point from, Cell from_cell,
                 Point goal) {
  const Cell g = grid.cell_of(goal);
  if (space.connected(g, from_cell)) return g;
  const double dx = goal.x - from.x, dy = goal.y - from.y;
  const double len = std::hypot(dx, dy);
  if (!(len >= 1e-9)) return from_cell;
  const double step = grid.resolution() / 2;
  const double ux = dx / len * step, uy = dy / len * step;
  for (int i = 1;; ++i) {  // beyond the goal
    const Cell c = grid.cell_of({goal.x + ux * i, goal.y + uy * i});
    if (!grid.contains(c)) break;
    if (space.connected(c, from_cell)) return c;
  }
  Cell last = from_cell;  // the ray left the map: the last reachable cell before the goal
  const int n = static_cast<int>(len / step);
  for (int i = 1; i <= n; ++i) {
    const Cell c = grid.cell_of({from.x + ux * i, from.y + uy * i});
    if (!space.connected(c, from_cell)) break;
    last = c;
  }
  return last;
}

}  // namespace vigil
