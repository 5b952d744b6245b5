// The straight grid line between two cells, as used to count walls.
//
// A Bresenham-equivalent digital line: one cell per step along the major
// axis, the minor offset at step i being i * |d_minor| / |d_major| rounded
// half up in magnitude and then given the sign of d_minor. Rounding the
// magnitude (not the signed value) makes the line mirror-symmetric: the line
// from s to s + (dx, dy) is the reflection of the line to s + (-dx, dy), so
// a symmetric room gets a symmetric signal map. The classic Bresenham loop
// breaks exact ties towards one side and would not be.
//
// Both end cells are visited. Integer arithmetic only: the same cells on
// every machine. A visitor that returns bool ends the walk by returning
// false (a line-of-sight test stops at the first wall).
#pragma once

#include <cstdlib>
#include <type_traits>

#include "core/occupancy_grid.h"

namespace vigil {

// Calls visit(x, y) for every cell of the line from a to b, a first, or
// until a bool visitor returns false.
template <typename Visit>
inline void ForEachLineCell(Cell a, Cell b, Visit&& visit) {
  const int dx = b.x - a.x, dy = b.y - a.y;
  const int ax = std::abs(dx), ay = std::abs(dy);
  const int sx = dx < 0 ? -1 : 1, sy = dy < 0 ? -1 : 1;
  int x = a.x, y = a.y;
  auto go_on = [&](int cx, int cy) {
    if constexpr (std::is_same_v<std::invoke_result_t<Visit&, int, int>, bool>) {
      return visit(cx, cy);
    } else {
      visit(cx, cy);
      return true;
    }
  };
  if (!go_on(x, y)) return;
  if (ax >= ay) {
    int acc = ax;  // 2*i*ay + ax, reduced modulo 2*ax
    for (int i = 0; i < ax; ++i) {
      x += sx;
      acc += 2 * ay;
      if (acc >= 2 * ax) {
        acc -= 2 * ax;
        y += sy;
      }
      if (!go_on(x, y)) return;
    }
  } else {
    int acc = ay;
    for (int i = 0; i < ay; ++i) {
      y += sy;
      acc += 2 * ax;
      if (acc >= 2 * ay) {
        acc -= 2 * ay;
        x += sx;
      }
      if (!go_on(x, y)) return;
    }
  }
}

}  // namespace vigil
