#include "core/free_space.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <set>
#include <vector>

namespace vigil {
namespace {

// Two 4 x 5 rooms either side of a full wall at x = 4.
OccupancyGrid TwoRooms() {
  OccupancyGrid g(9, 5, 0.1);
  for (int y = 0; y < 5; ++y) g.set_occupied({4, y}, true);
  return g;
}

TEST(FreeSpaceTest, WallSeparatesTwoRooms) {
  const OccupancyGrid g = TwoRooms();
  const FreeSpace fs(g);
  ASSERT_EQ(fs.component_count(), 2);
  const int left = fs.component({0, 0});
  const int right = fs.component({8, 4});
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  EXPECT_NE(left, right);
  EXPECT_EQ(fs.component_size(left), 20);
  EXPECT_EQ(fs.component_size(right), 20);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 9; ++x) {
      if (x != 4) {
        EXPECT_EQ(fs.component({x, y}), x < 4 ? left : right);
      }
    }
  }
  EXPECT_TRUE(fs.connected({0, 0}, {3, 4}));
  EXPECT_TRUE(fs.connected({5, 0}, {8, 4}));
  EXPECT_FALSE(fs.connected({3, 2}, {5, 2}));
}

TEST(FreeSpaceTest, OccupiedAndOutsideCellsHaveNoComponent) {
  const OccupancyGrid g = TwoRooms();
  const FreeSpace fs(g);
  EXPECT_EQ(fs.component({4, 2}), -1);
  EXPECT_EQ(fs.component({-1, 0}), -1);
  EXPECT_EQ(fs.component({9, 0}), -1);
  EXPECT_EQ(fs.component({0, 5}), -1);
  EXPECT_EQ(fs.component({0, -1}), -1);
  // Two occupied cells share the "no component" label but are not connected.
  EXPECT_FALSE(fs.connected({4, 0}, {4, 1}));
  EXPECT_FALSE(fs.connected({4, 0}, {3, 0}));
  EXPECT_FALSE(fs.connected({-1, 0}, {-1, 0}));
}

TEST(FreeSpaceTest, AGapInTheWallJoinsTheRooms) {
  OccupancyGrid g = TwoRooms();
  g.set_occupied({4, 3}, false);
  const FreeSpace fs(g);
  EXPECT_EQ(fs.component_count(), 1);
  EXPECT_EQ(fs.component_size(0), 41);
  EXPECT_TRUE(fs.connected({0, 0}, {8, 0}));
}

TEST(FreeSpaceTest, CellsTouchingOnlyAtACornerAreNotConnected) {
  // Drawn top row (y = 1) first:
  //   # .      (0,1) occupied, (1,1) free
  //   . #      (0,0) free,     (1,0) occupied
  OccupancyGrid g(2, 2, 1.0);
  g.set_occupied({1, 0}, true);
  g.set_occupied({0, 1}, true);
  const FreeSpace fs(g);
  EXPECT_EQ(fs.component_count(), 2);
  EXPECT_FALSE(fs.connected({0, 0}, {1, 1}));
  EXPECT_EQ(fs.component_size(fs.component({0, 0})), 1);
  EXPECT_EQ(fs.component_size(fs.component({1, 1})), 1);
}

TEST(FreeSpaceTest, RoomsMeetingAtADiagonalGapStaySeparate) {
  // A 3 x 3 room (x 0..2, y 0..2) and a 4 x 2 room (x 4..7, y 4..5), joined
  // only through cell (3, 3), which touches (2, 2) and (4, 4) at corners.
  OccupancyGrid g(8, 6, 1.0);
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 8; ++x) {
      const bool room_a = x <= 2 && y <= 2;
      const bool room_b = x >= 4 && y >= 4;
      const bool link = x == 3 && y == 3;
      g.set_occupied({x, y}, !(room_a || room_b || link));
    }
  }
  const FreeSpace fs(g);
  EXPECT_EQ(fs.component_count(), 3);
  EXPECT_EQ(fs.component_size(fs.component({0, 0})), 9);
  EXPECT_EQ(fs.component_size(fs.component({7, 5})), 8);
  EXPECT_EQ(fs.component_size(fs.component({3, 3})), 1);
  EXPECT_FALSE(fs.connected({2, 2}, {3, 3}));
  EXPECT_FALSE(fs.connected({3, 3}, {4, 4}));
  EXPECT_FALSE(fs.connected({0, 0}, {7, 5}));
}

TEST(FreeSpaceTest, EmptyAndFullGrids) {
  const OccupancyGrid empty(7, 3, 1.0);
  const FreeSpace a(empty);
  EXPECT_EQ(a.component_count(), 1);
  EXPECT_EQ(a.component_size(0), 21);
  EXPECT_TRUE(a.connected({0, 0}, {6, 2}));

  OccupancyGrid full(4, 4, 1.0);
  for (int i = 0; i < 16; ++i) full.set_occupied(full.cell_at_index(i), true);
  const FreeSpace b(full);
  EXPECT_EQ(b.component_count(), 0);
  EXPECT_EQ(b.component({1, 1}), -1);
}

TEST(FreeSpaceTest, MatchesABreadthFirstSearchOnRandomGrids) {
  // Labels are a partition of the free cells into 4-connected classes:
  // checked against a plain BFS written here.
  std::mt19937_64 rng(20260514);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 10 + static_cast<int>(rng() % 30), h = 10 + static_cast<int>(rng() % 30);
    OccupancyGrid g(w, h, 1.0);
    const std::uint64_t pct = 30 + rng() % 25;
    for (int i = 0; i < w * h; ++i) g.set_occupied(g.cell_at_index(i), rng() % 100 < pct);
    const FreeSpace fs(g);

    std::vector<int> mine(w * h, -1);
    std::vector<int> sizes;
    for (int s = 0; s < w * h; ++s) {
      if (g.occupied(g.cell_at_index(s)) || mine[s] >= 0) continue;
      const int id = static_cast<int>(sizes.size());
      sizes.push_back(0);
      std::vector<int> queue{s};
      mine[s] = id;
      for (std::size_t q = 0; q < queue.size(); ++q) {
        const Cell c = g.cell_at_index(queue[q]);
        ++sizes[id];
        const Cell nb[4] = {{c.x + 1, c.y}, {c.x - 1, c.y}, {c.x, c.y + 1}, {c.x, c.y - 1}};
        for (Cell n : nb) {
          if (g.free(n) && mine[g.index(n)] < 0) {
            mine[g.index(n)] = id;
            queue.push_back(g.index(n));
          }
        }
      }
    }
    ASSERT_EQ(fs.component_count(), static_cast<int>(sizes.size()));
    // The same partition, whatever the numbering: a bijection of labels.
    std::vector<int> map_to_mine(sizes.size(), -1);
    int total = 0;
    for (int i = 0; i < w * h; ++i) {
      const Cell c = g.cell_at_index(i);
      const int theirs = fs.component(c);
      if (mine[i] < 0) {
        ASSERT_EQ(theirs, -1);
        continue;
      }
      ASSERT_GE(theirs, 0);
      ASSERT_LT(theirs, fs.component_count());
      if (map_to_mine[theirs] < 0) map_to_mine[theirs] = mine[i];
      ASSERT_EQ(map_to_mine[theirs], mine[i]) << "trial " << trial;
    }
    std::set<int> distinct(map_to_mine.begin(), map_to_mine.end());
    ASSERT_EQ(distinct.size(), sizes.size());
    for (int id = 0; id < fs.component_count(); ++id) {
      ASSERT_GE(map_to_mine[id], 0) << "label " << id << " holds no cell";
      ASSERT_EQ(fs.component_size(id), sizes[map_to_mine[id]]);
      total += fs.component_size(id);
    }
    EXPECT_EQ(total, g.free_cell_count());
  }
}

}  // namespace
}  // namespace vigil
