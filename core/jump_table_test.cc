#include "core/jump_table.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>

namespace vigil {
namespace {

// The scans the table replaces, cell by cell: how far a scan from (x,y)
// along d runs, in the table's encoding.
class ReferenceScan {
 public:
  explicit ReferenceScan(const OccupancyGrid& g) : g_(g) {}

  int Straight(int x, int y, int dx, int dy) const {
    for (int k = 1;; ++k) {
      x += dx;
      y += dy;
      if (!free(x, y)) return -(k - 1);
      if (Forced(x, y, dx, dy)) return k;
    }
  }
  int Diagonal(int x, int y, int dx, int dy) const {
    for (int k = 1;; ++k) {
      if (!free(x + dx, y + dy) || !free(x + dx, y) || !free(x, y + dy)) return -(k - 1);
      x += dx;
      y += dy;
      if (Straight(x, y, dx, 0) > 0 || Straight(x, y, 0, dy) > 0) return k;
    }
  }

 private:
  bool free(int x, int y) const { return !g_.occupied({x, y}); }
  bool Forced(int x, int y, int dx, int dy) const {
    if (dx != 0) return (free(x, y + 1) && !free(x - dx, y + 1)) || (free(x, y - 1) && !free(x - dx, y - 1));
    return (free(x + 1, y) && !free(x + 1, y - dy)) || (free(x - 1, y) && !free(x - 1, y - dy));
  }
  const OccupancyGrid& g_;
};

TEST(JumpTableTest, MatchesCellByCellScansOnRandomGrids) {
  std::mt19937_64 rng(20261214);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 5 + static_cast<int>(rng() % 40), h = 5 + static_cast<int>(rng() % 40);
    OccupancyGrid g(w, h, 0.1);
    const double density = 0.05 + 0.4 * ((rng() >> 11) * 0x1.0p-53);
    for (int i = 0; i < w * h; ++i) g.set_occupied(g.cell_at_index(i), (rng() >> 11) * 0x1.0p-53 < density);
    const JumpTable table(g);
    const ReferenceScan ref(g);
    ASSERT_EQ(table.cell_count(), w * h);
    for (int d = 0; d < 8; ++d) {
      const Cell dir = JumpTable::kDirections[d];
      for (int i = 0; i < w * h; ++i) {
        const Cell c = g.cell_at_index(i);
        if (g.occupied(c)) continue;
        const int want = dir.x != 0 && dir.y != 0 ? ref.Diagonal(c.x, c.y, dir.x, dir.y)
                                                  : ref.Straight(c.x, c.y, dir.x, dir.y);
        ASSERT_EQ(table.distance(d, i), want) << "grid " << trial << " cell (" << c.x << ", " << c.y
                                              << ") direction (" << dir.x << ", " << dir.y << ")";
      }
    }
  }
}

TEST(JumpTableTest, EmptyCorridorRunsToTheEdge) {
  OccupancyGrid g(10, 1, 0.1);
  const JumpTable table(g);
  // Along a one-cell corridor nothing is forced: the scans run to the ends.
  EXPECT_EQ(table.distance(JumpTable::DirectionIndex(1, 0), 0), -9);
  EXPECT_EQ(table.distance(JumpTable::DirectionIndex(-1, 0), 9), -9);
  EXPECT_EQ(table.distance(JumpTable::DirectionIndex(0, 1), 4), 0);
  EXPECT_EQ(table.distance(JumpTable::DirectionIndex(1, 1), 4), 0);
}

TEST(JumpTableTest, CornerOfAWallIsAJumpPoint) {
  // A wall below row 1 that ends at x = 4: moving east along row 1, the
  // cell past the wall's end (x = 5) has a forced neighbour below it.
  OccupancyGrid g(10, 3, 0.1);
  for (int x = 0; x < 5; ++x) g.set_occupied({x, 2}, true);
  const JumpTable table(g);
  EXPECT_EQ(table.distance(JumpTable::DirectionIndex(1, 0), g.index({0, 1})), 5);
  EXPECT_EQ(table.distance(JumpTable::DirectionIndex(1, 0), g.index({5, 1})), -4);
}

}  // namespace
}  // namespace vigil
