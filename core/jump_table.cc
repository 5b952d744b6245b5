// Each direction is one pass that visits cells against the direction, so a
// cell's successor along the ray is already filled in:
//
//   d(c) = 0                      when the step from c is blocked
//        = 1                      when the cell stepped into is a jump point
//        = d(next) + 1 or - 1     otherwise (carrying the sign of next's)
//
// A straight step into x along (dx,0) makes x a jump point when a neighbour
// beside x is free and the one beside its predecessor is not (a forced
// neighbour); a diagonal step makes x one when either straight scan from x
// finds one. Those are the rules of path_planner.cc, read off the grid.
#include "core/jump_table.h"

#include <cstdlib>

namespace vigil {

int JumpTable::DirectionIndex(int dx, int dy) {
  for (int d = 0; d < 8; ++d) {
    if (kDirections[d].x == dx && kDirections[d].y == dy) return d;
  }
  std::abort();  // (0,0) is no direction: a caller's bug
}

JumpTable::JumpTable(const OccupancyGrid& grid)
    : cells_(grid.cell_count()), table_(static_cast<std::size_t>(8) * grid.cell_count(), 0) {
  const int w = grid.width(), h = grid.height();
  auto free = [&](int x, int y) { return !grid.occupied({x, y}); };
  auto at = [&](int d, int x, int y) -> std::int16_t& {
    return table_[static_cast<std::size_t>(d) * cells_ + y * w + x];
  };
  auto forced = [&](int x, int y, int dx, int dy) {
    if (dx != 0) {
      return (free(x, y + 1) && !free(x - dx, y + 1)) || (free(x, y - 1) && !free(x - dx, y - 1));
    }
    return (free(x + 1, y) && !free(x + 1, y - dy)) || (free(x - 1, y) && !free(x - 1, y - dy));
  };
  auto extend = [](int next) { return static_cast<std::int16_t>(next > 0 ? next + 1 : next - 1); };

  for (int d = 0; d < 8; ++d) {
    const int dx = kDirections[d].x, dy = kDirections[d].y;
    const int hd = DirectionIndex(dx == 0 ? 1 : dx, 0), vd = DirectionIndex(0, dy == 0 ? 1 : dy);
    const bool diagonal = dx != 0 && dy != 0;
    // Against the direction: rows against dy, cells of a row against dx.
    for (int yi = 0; yi < h; ++yi) {
      const int y = dy > 0 ? h - 1 - yi : yi;
      for (int xi = 0; xi < w; ++xi) {
        const int x = dx > 0 ? w - 1 - xi : xi;
        const int nx = x + dx, ny = y + dy;
        std::int16_t v;
        if (!free(nx, ny) || (diagonal && (!free(nx, y) || !free(x, ny)))) {
          v = 0;
        } else if (!diagonal) {
          v = forced(nx, ny, dx, dy) ? 1 : extend(at(d, nx, ny));
        } else {
          v = (at(hd, nx, ny) > 0 || at(vd, nx, ny) > 0) ? 1 : extend(at(d, nx, ny));
        }
        at(d, x, y) = v;
      }
    }
  }
}

}  // namespace vigil
