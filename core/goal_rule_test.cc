// The obstacle-goal rule (paper section 2.5): a goal in an obstacle moves
// along the robot->goal direction to the first free, reachable cell beyond.
//
// Every grid here has 0.5 m cells with the origin at (0, 0), so cell (cx, cy)
// has its centre at (cx/2 + 0.25, cy/2 + 0.25) and the ray is marched in
// 0.25 m steps; expected cells follow from that arithmetic.
#include "core/goal_rule.h"

#include <gtest/gtest.h>

#include <ostream>

#include "core/free_space.h"
#include "core/occupancy_grid.h"

namespace vigil {

std::ostream& operator<<(std::ostream& os, const Cell& c) { return os << "(" << c.x << ", " << c.y << ")"; }

namespace {

Point Centre(int cx, int cy) { return {cx * 0.5 + 0.25, cy * 0.5 + 0.25}; }

void Wall(OccupancyGrid& g, int x0, int x1, int y0, int y1) {
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) g.set_occupied({x, y}, true);
  }
}

Cell Resolve(const OccupancyGrid& g, Cell from, Point goal) {
  const FreeSpace space(g);
  return ResolveGoal(g, space, g.cell_center(from), from, goal);
}

TEST(GoalRuleTest, ReachableFreeGoalIsUnchanged) {
  OccupancyGrid g(20, 10, 0.5);
  Wall(g, 10, 10, 2, 9);  // a wall the goal is not in
  EXPECT_EQ(Resolve(g, {2, 5}, {7.3, 2.1}), (Cell{14, 4}));
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(15, 8)), (Cell{15, 8}));  // behind the wall, reachable round it
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(2, 5)), (Cell{2, 5}));    // its own cell
  EXPECT_EQ(Resolve(g, {2, 5}, {1.3, 2.6}), (Cell{2, 5}));      // off-centre in its own cell
}

TEST(GoalRuleTest, GoalInAWallMovesToTheFirstFreeCellBeyond) {
  // Wall 3 cells thick at x = 10..12, with a gap in row 0 so the far side
  // is reachable.
  OccupancyGrid g(24, 10, 0.5);
  Wall(g, 10, 12, 1, 9);
  // Goal in the middle of the wall, robot due west: 6.0 and 6.25 m are in
  // column 12 (wall), 6.5 m is column 13.
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(11, 5)), (Cell{13, 5}));
  // Goal in the wall's near face: the same first free cell.
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(10, 5)), (Cell{13, 5}));
  // Off-centre goal, robot due west in another row: the ray keeps its row.
  EXPECT_EQ(Resolve(g, {0, 7}, {5.1, 3.8}), (Cell{13, 7}));
  // From the far side, towards the west: the first free cell is column 9.
  EXPECT_EQ(Resolve(g, {20, 5}, Centre(11, 5)), (Cell{9, 5}));
}

TEST(GoalRuleTest, GoalInAWallMovesVertically) {
  // A wall two rows thick (y = 4, 5) with a gap at x = 23.
  OccupancyGrid g(24, 12, 0.5);
  Wall(g, 0, 22, 4, 5);
  // Robot below at (5, 1), goal in row 4: 2.5 and 2.75 m are row 5, 3.0 m row 6.
  EXPECT_EQ(Resolve(g, {5, 1}, Centre(5, 4)), (Cell{5, 6}));
  // From above, goal in row 5: 2.5 m is row 5, 2.25 and 2.0 m row 4, 1.75 m row 3.
  EXPECT_EQ(Resolve(g, {5, 10}, Centre(5, 5)), (Cell{5, 3}));
}

TEST(GoalRuleTest, GoalInAWallMovesAlongADiagonal) {
  // Wall at x = 10, 11 over y = 0..14; the gap in row 15 keeps the east side
  // reachable. Robot at (4, 2) centre (2.25, 1.25), goal (10, 8) centre
  // (5.25, 4.25): a 45-degree ray. Beyond the goal, step i is at
  // (5.25 + 0.1768 i, 4.25 + 0.1768 i): i = 1 (10, 8), i = 2..4 (11, 9),
  // i = 5 (6.134, 5.134) -> (12, 10), free.
  OccupancyGrid g(24, 16, 0.5);
  Wall(g, 10, 11, 0, 14);
  EXPECT_EQ(Resolve(g, {4, 2}, Centre(10, 8)), (Cell{12, 10}));
}

TEST(GoalRuleTest, UnreachablePocketIsSkipped) {
  // A closed box (ring x = 10..14, y = 3..7) around a free pocket
  // x = 11..13, y = 4..6 that no robot outside can enter.
  OccupancyGrid g(24, 10, 0.5);
  Wall(g, 10, 14, 3, 3);
  Wall(g, 10, 14, 7, 7);
  Wall(g, 10, 10, 3, 7);
  Wall(g, 14, 14, 3, 7);
  ASSERT_TRUE(g.free({12, 5}));
  // Goal in the pocket (12, 5): the ray passes the pocket's column 13
  // (6.5, 6.75 m), the ring's column 14 (7.0, 7.25 m), and stops in 15.
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(12, 5)), (Cell{15, 5}));
  // A goal in the ring's near wall goes through the pocket to the same cell.
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(10, 5)), (Cell{15, 5}));
  // A robot inside the pocket may go anywhere in it.
  EXPECT_EQ(Resolve(g, {11, 4}, Centre(13, 6)), (Cell{13, 6}));
}

TEST(GoalRuleTest, RayLeavingTheMapFallsBackToTheLastReachableCell) {
  // A wall over the map's east edge (x = 20..23): beyond the goal the ray
  // leaves the map, so the goal is the last reachable cell on the way from
  // the robot: the march 1.5, 1.75, ... 9.75 m stays in free columns 3..19,
  // 10.0 m is column 20, the wall.
  OccupancyGrid g(24, 10, 0.5);
  Wall(g, 20, 23, 0, 9);
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(22, 5)), (Cell{19, 5}));
  // A robot against the wall already: its own cell.
  EXPECT_EQ(Resolve(g, {19, 5}, Centre(22, 5)), (Cell{19, 5}));
}

TEST(GoalRuleTest, GoalOutsideTheMapFallsBackToTheEdge) {
  OccupancyGrid g(24, 10, 0.5);
  // Far east of the map (x = 30 m; the map ends at 12 m): the last column.
  EXPECT_EQ(Resolve(g, {2, 5}, {30.0, 2.75}), (Cell{23, 5}));
  // South of it (y < 0): the bottom row.
  EXPECT_EQ(Resolve(g, {2, 5}, {1.25, -7.0}), (Cell{2, 0}));
}

TEST(GoalRuleTest, FreeButUnreachableRegionUpToTheEdgeFallsBack) {
  // A full-height wall at x = 10, 11 with free but unreachable space east of
  // it: the ray beyond the goal finds no reachable cell before leaving the
  // map, so the goal is the last reachable cell before the wall.
  OccupancyGrid g(24, 10, 0.5);
  Wall(g, 10, 11, 0, 9);
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(10, 5)), (Cell{9, 5}));
  EXPECT_EQ(Resolve(g, {2, 5}, Centre(16, 5)), (Cell{9, 5}));  // a goal in that region too
}

}  // namespace
}  // namespace vigil
