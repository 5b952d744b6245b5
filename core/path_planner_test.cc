#include "core/path_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <utility>
#include <vector>

#include "core/free_space.h"

namespace vigil {
namespace {

const double kSqrt2 = std::sqrt(2.0);

// Plain Dijkstra over the planner's move set: 8 neighbours, straight steps
// cost 1, diagonal steps sqrt(2) and only when both orthogonal cells they pass
// between are free. Returns the distance in cells, or +inf.
double Dijkstra(const OccupancyGrid& g, Cell start, Cell goal) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> dist(g.cell_count(), inf);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
  dist[g.index(start)] = 0;
  pq.push({0.0, g.index(start)});
  while (!pq.empty()) {
    auto [d, i] = pq.top();
    pq.pop();
    if (d > dist[i]) continue;
    const Cell c = g.cell_at_index(i);
    if (c == goal) return d;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const Cell n{c.x + dx, c.y + dy};
        if (g.occupied(n)) continue;
        double step = 1.0;
        if (dx != 0 && dy != 0) {
          if (g.occupied({c.x + dx, c.y}) || g.occupied({c.x, c.y + dy})) continue;
          step = kSqrt2;
        }
        const int j = g.index(n);
        if (d + step < dist[j]) {
          dist[j] = d + step;
          pq.push({dist[j], j});
        }
      }
    }
  }
  return inf;
}

// Every property a found path must have; returns the sum of its step costs.
double CheckPath(const OccupancyGrid& g, const GridPath& p, Cell start, Cell goal) {
  EXPECT_TRUE(p.found());
  if (p.cells.empty()) {
    ADD_FAILURE() << "found path has no cells";
    return 0;
  }
  EXPECT_EQ(p.cells.front(), start);
  EXPECT_EQ(p.cells.back(), goal);
  double sum = 0;
  for (std::size_t i = 0; i < p.cells.size(); ++i) {
    const Cell c = p.cells[i];
    EXPECT_TRUE(g.free(c)) << "cell " << i << " (" << c.x << ", " << c.y << ") is occupied";
    if (i == 0) continue;
    const Cell a = p.cells[i - 1];
    const int dx = c.x - a.x, dy = c.y - a.y;
    EXPECT_TRUE(std::abs(dx) <= 1 && std::abs(dy) <= 1 && (dx != 0 || dy != 0))
        << "step " << i << " is (" << dx << ", " << dy << ")";
    if (dx != 0 && dy != 0) {
      EXPECT_TRUE(g.free({a.x + dx, a.y}) && g.free({a.x, a.y + dy}))
          << "step " << i << " cuts a corner at (" << a.x << ", " << a.y << ")";
      sum += kSqrt2;
    } else {
      sum += 1.0;
    }
  }
  EXPECT_NEAR(sum, p.length_cells, 1e-9);
  return sum;
}

Cell RandomFreeCell(const OccupancyGrid& g, std::mt19937_64& rng) {
  for (;;) {
    const Cell c{static_cast<int>(rng() % static_cast<std::uint64_t>(g.width())),
                 static_cast<int>(rng() % static_cast<std::uint64_t>(g.height()))};
    if (g.free(c)) return c;
  }
}

OccupancyGrid RandomGrid(std::mt19937_64& rng) {
  const int w = 30 + static_cast<int>(rng() % 31), h = 30 + static_cast<int>(rng() % 31);
  OccupancyGrid g(w, h, 0.1);
  const double density = 0.20 + 0.15 * ((rng() >> 11) * 0x1.0p-53);
  for (int i = 0; i < w * h; ++i) {
    g.set_occupied(g.cell_at_index(i), (rng() >> 11) * 0x1.0p-53 < density);
  }
  return g;
}

TEST(PathPlannerTest, AStarMatchesDijkstraOnRandomGrids) {
  std::mt19937_64 rng(0x5eed2026);
  int found = 0, unreachable = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const OccupancyGrid g = RandomGrid(rng);
    const FreeSpace fs(g);
    PathPlanner with_space(g, &fs);
    PathPlanner without_space(g);
    // Both search modes, forced, on every query.
    PathPlanner jump(g, &fs), plain(g, &fs);
    jump.set_jps_threshold(0);
    plain.set_jps_threshold(INFINITY);
    for (int q = 0; q < 4; ++q) {
      const Cell s = RandomFreeCell(g, rng), t = RandomFreeCell(g, rng);
      SCOPED_TRACE(::testing::Message() << "trial " << trial << " query " << q << ": (" << s.x
                                        << ", " << s.y << ") -> (" << t.x << ", " << t.y << ")");
      const double want = Dijkstra(g, s, t);
      const GridPath a = with_space.Plan(s, t);
      const GridPath b = without_space.Plan(s, t);
      // Reachability under the no-corner-cutting 8-move set is exactly
      // 4-connectivity, which is what FreeSpace labels.
      EXPECT_EQ(fs.connected(s, t), std::isfinite(want));
      if (std::isfinite(want)) {
        ++found;
        ASSERT_EQ(a.outcome, GridPath::Outcome::kFound);
        ASSERT_EQ(b.outcome, GridPath::Outcome::kFound);
        EXPECT_NEAR(a.length_cells, want, 1e-9);
        EXPECT_NEAR(b.length_cells, want, 1e-9);
        CheckPath(g, a, s, t);
        CheckPath(g, b, s, t);
        for (PathPlanner* p : {&jump, &plain}) {
          const GridPath c = p->Plan(s, t);
          ASSERT_EQ(c.outcome, GridPath::Outcome::kFound);
          EXPECT_NEAR(c.length_cells, want, 1e-9);
          CheckPath(g, c, s, t);
        }
        // The free-space shortcut only refuses; it never changes a search.
        EXPECT_EQ(a.cells, b.cells);
      } else {
        ++unreachable;
        EXPECT_EQ(a.outcome, GridPath::Outcome::kUnreachable);
        EXPECT_EQ(b.outcome, GridPath::Outcome::kUnreachable);
        EXPECT_TRUE(a.cells.empty());
        EXPECT_TRUE(b.cells.empty());
      }
    }
  }
  // The sample must exercise both branches to mean anything.
  EXPECT_GT(found, 100);
  EXPECT_GT(unreachable, 50);
}

// Goals on the start's rows, columns and diagonals, and one step off them,
// on sparse grids: where the planner must cut a table scan short at the
// goal (a goal the jump table cannot know about).
TEST(PathPlannerTest, GoalsOnAndBesideTheStartsRaysOnSparseGrids) {
  std::mt19937_64 rng(0x9a1);
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int w = 20 + static_cast<int>(rng() % 30), h = 20 + static_cast<int>(rng() % 30);
    OccupancyGrid g(w, h, 0.1);
    const double density = 0.02 + 0.10 * ((rng() >> 11) * 0x1.0p-53);
    for (int i = 0; i < w * h; ++i) g.set_occupied(g.cell_at_index(i), (rng() >> 11) * 0x1.0p-53 < density);
    const FreeSpace fs(g);
    PathPlanner planner(g, &fs);
    const Cell s = RandomFreeCell(g, rng);
    for (int k = 1; k < 12; ++k) {
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          if (dx == 0 && dy == 0) continue;
          for (int off = -1; off <= 1; ++off) {
            // off shifts the goal sideways (for a straight ray) or along one
            // axis (for a diagonal), so k = min(|gx|, |gy|) is hit both ways.
            const Cell t = dx != 0 && dy != 0 ? Cell{s.x + k * dx + off * dx, s.y + k * dy}
                                              : Cell{s.x + k * dx + off * dy, s.y + k * dy + off * dx};
            if (g.occupied(t) || t == s) continue;
            SCOPED_TRACE(::testing::Message() << "grid " << trial << ": (" << s.x << ", " << s.y
                                              << ") -> (" << t.x << ", " << t.y << ")");
            const double want = Dijkstra(g, s, t);
            const GridPath p = planner.Plan(s, t);
            if (!std::isfinite(want)) {
              EXPECT_FALSE(p.found());
              continue;
            }
            ASSERT_TRUE(p.found());
            EXPECT_NEAR(p.length_cells, want, 1e-9);
            CheckPath(g, p, s, t);
            ++checked;
          }
        }
      }
    }
  }
  EXPECT_GT(checked, 3000);
}

TEST(PathPlannerTest, EmptyGridLengthIsOctileDistance) {
  const OccupancyGrid g(40, 25, 0.1);
  PathPlanner planner(g);
  std::mt19937_64 rng(7);
  for (int q = 0; q < 200; ++q) {
    const Cell s = RandomFreeCell(g, rng), t = RandomFreeCell(g, rng);
    const GridPath p = planner.Plan(s, t);
    ASSERT_TRUE(p.found());
    const int dx = std::abs(s.x - t.x), dy = std::abs(s.y - t.y);
    const int lo = std::min(dx, dy), hi = std::max(dx, dy);
    EXPECT_NEAR(p.length_cells, (hi - lo) + kSqrt2 * lo, 1e-9);
    EXPECT_NEAR(p.length_cells, OctileDistance(s, t), 1e-9);
    // A shortest path on an empty grid takes max(dx, dy) steps.
    EXPECT_EQ(p.cells.size(), static_cast<std::size_t>(hi + 1));
    CheckPath(g, p, s, t);
  }
}

TEST(PathPlannerTest, OctileDistanceByHand) {
  EXPECT_DOUBLE_EQ(OctileDistance({0, 0}, {0, 0}), 0.0);
  EXPECT_DOUBLE_EQ(OctileDistance({0, 0}, {5, 0}), 5.0);
  EXPECT_DOUBLE_EQ(OctileDistance({0, 0}, {0, -5}), 5.0);
  EXPECT_DOUBLE_EQ(OctileDistance({0, 0}, {3, 3}), 3 * kSqrt2);
  EXPECT_DOUBLE_EQ(OctileDistance({2, 7}, {5, 6}), 2 + kSqrt2);
  EXPECT_DOUBLE_EQ(OctileDistance({5, 6}, {2, 7}), 2 + kSqrt2);
  EXPECT_DOUBLE_EQ(OctileDistance({-1, -1}, {3, -10}), 5 + 4 * kSqrt2);
}

TEST(PathPlannerTest, DetourThroughAGapWithoutCuttingCorners) {
  // 5 x 5, wall x = 2 for y = 0..3, gap at (2, 4). From (0,0) to (4,0) the
  // path must enter and leave (2,4) straight: (1,4) -> (2,4) -> (3,4), since
  // the diagonals (1,3)->(2,4) and (2,4)->(3,3) pass the wall cell (2,3).
  // Each side: (0,0) -> (1,4) is octile 3 + sqrt2. Total 8 + 2 sqrt2.
  OccupancyGrid g(5, 5, 1.0);
  for (int y = 0; y <= 3; ++y) g.set_occupied({2, y}, true);
  PathPlanner planner(g);
  const GridPath p = planner.Plan({0, 0}, {4, 0});
  ASSERT_TRUE(p.found());
  EXPECT_NEAR(p.length_cells, 8 + 2 * kSqrt2, 1e-12);
  CheckPath(g, p, {0, 0}, {4, 0});
  bool via_gap = false;
  for (std::size_t i = 1; i + 1 < p.cells.size(); ++i) {
    if (p.cells[i] == Cell{2, 4}) {
      via_gap = true;
      EXPECT_EQ(p.cells[i - 1], (Cell{1, 4}));
      EXPECT_EQ(p.cells[i + 1], (Cell{3, 4}));
    }
  }
  EXPECT_TRUE(via_gap);
}

TEST(PathPlannerTest, DiagonalSqueezeIsRefused) {
  // Free (0,0) and (1,1) touch only at a corner: no path.
  OccupancyGrid g(2, 2, 1.0);
  g.set_occupied({1, 0}, true);
  g.set_occupied({0, 1}, true);
  PathPlanner planner(g);
  EXPECT_EQ(planner.Plan({0, 0}, {1, 1}).outcome, GridPath::Outcome::kUnreachable);
  // With one of the two cells free the diagonal is still refused (it would
  // clip the other), so the path goes round: two straight steps.
  g.set_occupied({1, 0}, false);
  PathPlanner p2(g);
  const GridPath p = p2.Plan({0, 0}, {1, 1});
  ASSERT_TRUE(p.found());
  EXPECT_DOUBLE_EQ(p.length_cells, 2.0);
  ASSERT_EQ(p.cells.size(), 3u);
  EXPECT_EQ(p.cells[1], (Cell{1, 0}));
}

TEST(PathPlannerTest, StartEqualsGoal) {
  const OccupancyGrid g(4, 4, 1.0);
  PathPlanner planner(g);
  const GridPath p = planner.Plan({2, 1}, {2, 1});
  ASSERT_TRUE(p.found());
  EXPECT_EQ(p.length_cells, 0.0);
  ASSERT_EQ(p.cells.size(), 1u);
  EXPECT_EQ(p.cells[0], (Cell{2, 1}));
}

OccupancyGrid WalledInGoal() {
  // 20 x 12 room with a closed 3 x 3 box of wall around (15, 6).
  OccupancyGrid g(20, 12, 0.1);
  for (int y = 5; y <= 7; ++y) {
    for (int x = 14; x <= 16; ++x) {
      if (x != 15 || y != 6) g.set_occupied({x, y}, true);
    }
  }
  return g;
}

TEST(PathPlannerTest, UnreachableGoalWithAndWithoutFreeSpace) {
  const OccupancyGrid g = WalledInGoal();
  const FreeSpace fs(g);
  PathPlanner fast(g, &fs);
  const GridPath a = fast.Plan({1, 1}, {15, 6});
  EXPECT_EQ(a.outcome, GridPath::Outcome::kUnreachable);
  EXPECT_TRUE(a.cells.empty());
  EXPECT_FALSE(a.found());
  EXPECT_EQ(a.expanded, 0);  // refused by the labels, no search

  // Without labels the search must exhaust the outer region and stop: every
  // free cell outside the box is expanded at most once.
  PathPlanner slow(g);
  const GridPath b = slow.Plan({1, 1}, {15, 6});
  EXPECT_EQ(b.outcome, GridPath::Outcome::kUnreachable);
  EXPECT_TRUE(b.cells.empty());
  EXPECT_LE(b.expanded, 20 * 12 - 9);
  EXPECT_GT(b.expanded, 0);
  // And the other way round, from inside the box.
  EXPECT_EQ(slow.Plan({15, 6}, {1, 1}).outcome, GridPath::Outcome::kUnreachable);
  // The planner still works after a failed query.
  const GridPath c = slow.Plan({1, 1}, {5, 1});
  ASSERT_TRUE(c.found());
  EXPECT_DOUBLE_EQ(c.length_cells, 4.0);
}

TEST(PathPlannerTest, BlockedEndpoints) {
  const OccupancyGrid g = WalledInGoal();
  const FreeSpace fs(g);
  for (bool use_space : {false, true}) {
    SCOPED_TRACE(use_space);
    PathPlanner planner(g, use_space ? &fs : nullptr);
    EXPECT_EQ(planner.Plan({14, 5}, {1, 1}).outcome, GridPath::Outcome::kStartBlocked);
    EXPECT_EQ(planner.Plan({1, 1}, {14, 5}).outcome, GridPath::Outcome::kGoalBlocked);
    EXPECT_TRUE(planner.Plan({1, 1}, {14, 5}).cells.empty());
    // Outside the grid counts as occupied.
    EXPECT_EQ(planner.Plan({-1, 0}, {1, 1}).outcome, GridPath::Outcome::kStartBlocked);
    EXPECT_EQ(planner.Plan({1, 1}, {20, 0}).outcome, GridPath::Outcome::kGoalBlocked);
    EXPECT_EQ(planner.Plan({1, 1}, {0, 12}).outcome, GridPath::Outcome::kGoalBlocked);
  }
}

// A reused planner, and a reused answer (Plan into the same GridPath,
// whose cells from the query before must not leak into the next, found or
// not), agree with a fresh planner's answer.
TEST(PathPlannerTest, ReusedPlannerAgreesWithFreshPlanners) {
  std::mt19937_64 rng(99);
  for (int trial = 0; trial < 5; ++trial) {
    const OccupancyGrid g = RandomGrid(rng);
    const FreeSpace fs(g);
    PathPlanner reused(g);
    PathPlanner reused_fs(g, &fs);
    GridPath into;
    for (int q = 0; q < 60; ++q) {
      // Mostly free endpoints, now and then a blocked one.
      Cell s = RandomFreeCell(g, rng), t = RandomFreeCell(g, rng);
      if (rng() % 10 == 0) {
        t = {static_cast<int>(rng() % static_cast<std::uint64_t>(g.width())),
             static_cast<int>(rng() % static_cast<std::uint64_t>(g.height()))};
      }
      PathPlanner fresh(g);
      const GridPath want = fresh.Plan(s, t);
      const GridPath got = reused.Plan(s, t);
      const GridPath got_fs = reused_fs.Plan(s, t);
      ASSERT_EQ(got.outcome, want.outcome) << "trial " << trial << " query " << q;
      EXPECT_EQ(got.cells, want.cells);
      EXPECT_EQ(got.length_cells, want.length_cells);
      EXPECT_EQ(got.expanded, want.expanded);
      EXPECT_EQ(got_fs.outcome, want.outcome);
      EXPECT_EQ(got_fs.cells, want.cells);
      reused.Plan(s, t, into);
      EXPECT_EQ(into.outcome, want.outcome);
      EXPECT_EQ(into.cells, want.cells);
      EXPECT_EQ(into.length_cells, want.length_cells);
      EXPECT_EQ(into.expanded, want.expanded);
    }
  }
}

}  // namespace
}  // namespace vigil
