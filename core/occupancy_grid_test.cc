// cell_of: the inline floor must agree with std::floor everywhere a robot
// can be, and clamp everything else outside the grid.
#include "core/occupancy_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/random.h"

namespace vigil {
namespace {

Cell Reference(const OccupancyGrid& g, Point p) {
  auto axis = [](double v, int size) {
    if (!(v >= -1.0)) return -1;
    if (v > size) return size;
    return static_cast<int>(std::floor(v));
  };
  return {axis((p.x - g.origin().x) / g.resolution(), g.width()),
          axis((p.y - g.origin().y) / g.resolution(), g.height())};
}

TEST(OccupancyGrid, CellOfMatchesFloorOnRandomAndBoundaryPoints) {
  const OccupancyGrid g(688, 499, 0.075, {-12.3, 4.5});
  Rng rng(42);
  for (int i = 0; i < 200000; ++i) {
    // Spans the grid and a margin around it (negative cells included).
    const Point p{-12.3 - 2 + rng.Uniform() * (688 * 0.075 + 4), 4.5 - 2 + rng.Uniform() * (499 * 0.075 + 4)};
    const Cell a = g.cell_of(p), b = Reference(g, p);
    ASSERT_EQ(a, b) << p.x << "," << p.y;
  }
  for (int x = -2; x <= 690; ++x) {
    for (double f : {0.0, 0.5, 1.0, -1e-12, 1e-12}) {
      const Point p{-12.3 + (x + f) * 0.075, 4.5 + f * 0.075};
      ASSERT_EQ(g.cell_of(p), Reference(g, p)) << x << " " << f;
    }
  }
  // Every cell centre lies in its own cell.
  for (int y = 0; y < g.height(); y += 7) {
    for (int x = 0; x < g.width(); ++x) ASSERT_EQ(g.cell_of(g.cell_center({x, y})), (Cell{x, y}));
  }
}

TEST(OccupancyGrid, CellOfClampsNonFiniteAndFarPointsOutsideTheGrid) {
  const OccupancyGrid g(10, 5, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(g.cell_of({nan, nan}), (Cell{-1, -1}));
  EXPECT_EQ(g.cell_of({inf, -inf}), (Cell{10, -1}));
  EXPECT_EQ(g.cell_of({1e300, -1e300}), (Cell{10, -1}));
  EXPECT_EQ(g.cell_of({-0.5, -1.0}), (Cell{-1, -1}));
  EXPECT_EQ(g.cell_of({9.999, 4.0}), (Cell{9, 4}));
  EXPECT_FALSE(g.contains(g.cell_of({10.0, 5.0})));
}

}  // namespace
}  // namespace vigil
