// A* with jump-point pruning (JPS, Harabor & Grastien 2011), in the variant
// for grids where diagonal steps may not cut corners. Plain A* is kept as
// an option (set_jps_threshold): measured on trials, where a planned path is
// always one whose straight line is blocked, plain A* was 7x slower even for
// goals two metres away, since the detour round a wall is what it explores.
//
// Plain A* on a 300k-cell map expands most of a building to cross it; JPS
// expands only "jump points" and skips the cells in between. The skipping
// is a look-up in the map's JumpTable (how far each scan runs, computed once
// per map), cut short where the goal lies on the ray, so one query costs its
// expansions and nothing per cell crossed. It is still A* with the octile
// heuristic and returns a shortest path; only equal-length alternatives may
// differ from plain A*'s.
//
// Goal handling, which the table cannot know: a straight scan returns the
// goal when the goal lies on the ray no further than the scan runs. A
// diagonal scan from (x,y) toward a goal strictly inside its quadrant meets
// the goal's row or column after k = min(|gx-x|, |gy-y|) steps; that cell is
// a jump point when the scan gets that far and a straight scan from it
// reaches the goal (or it is the goal).
//
// Pruning rules when no corner may be cut (derived, not copied):
//   straight step (dx,0) into x: (x, y±1) is forced when (x-dx, y±1) is
//     occupied, since the diagonal from x's predecessor that would reach it
//     is blocked; then x is a jump point and its successors are (dx,0),
//     (0,±1) and (dx,±1). Vertical steps are the same with axes swapped.
//   diagonal step (dx,dy) into x: nothing is ever forced (the two orthogonal
//     cells it passed are free, so every other neighbour is reached as
//     cheaply without x); x is a jump point when a straight scan along
//     (dx,0) or (0,dy) from x finds one. Successors: (dx,0), (0,dy), (dx,dy).
// Correctness is checked against Dijkstra on random maps (path_planner_test).
#include "core/path_planner.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>

namespace vigil {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

// Min-heap order on (f, h, index): a total order, so the same path comes
// out on every platform.
struct Later {
  template <typename E>
  bool operator()(const E& a, const E& b) const {
    if (a.f != b.f) return a.f > b.f;
    if (a.h != b.h) return a.h > b.h;
    return a.index > b.index;
  }
};

int Sign(int v) { return (v > 0) - (v < 0); }

// The jump-point scans of the search, answered from the JumpTable.
class Jumps {
 public:
  Jumps(const JumpTable& t, int w, Cell goal) : t_(t), w_(w), goal_(goal), goal_i_(goal.y * w + goal.x) {}

  // From (x,y) along straight (dx,dy): the first jump point's index, the
  // goal's when it comes first, or -1 when the scan hits a wall.
  int Straight(int x, int y, int dx, int dy) const {
    const int d = t_.distance(JumpTable::DirectionIndex(dx, dy), y * w_ + x);
    if (ReachesGoal(x, y, dx, dy, d)) return goal_i_;
    return d > 0 ? (y + d * dy) * w_ + x + d * dx : -1;
  }

  int Diagonal(int x, int y, int dx, int dy) const {
    const int d = t_.distance(JumpTable::DirectionIndex(dx, dy), y * w_ + x);
    const int reach = d > 0 ? d : -d;
    const int gx = (goal_.x - x) * dx, gy = (goal_.y - y) * dy;  // goal ahead when both > 0
    if (gx > 0 && gy > 0) {
      const int k = std::min(gx, gy);
      if (k <= reach) {
        const int cx = x + k * dx, cy = y + k * dy;
        if (gx == gy) return goal_i_;
        if (gx > gy ? ReachesGoal(cx, cy, dx, 0, t_.distance(JumpTable::DirectionIndex(dx, 0), cy * w_ + cx))
                    : ReachesGoal(cx, cy, 0, dy, t_.distance(JumpTable::DirectionIndex(0, dy), cy * w_ + cx))) {
          return cy * w_ + cx;
        }
      }
    }
    return d > 0 ? (y + d * dy) * w_ + x + d * dx : -1;
  }

 private:
  // Whether a straight scan from (x,y) that runs `d` (a table entry) meets
  // the goal on its way.
  bool ReachesGoal(int x, int y, int dx, int dy, int d) const {
    int along;
    if (dx != 0) {
      if (goal_.y != y) return false;
      along = (goal_.x - x) * dx;
    } else {
      if (goal_.x != x) return false;
      along = (goal_.y - y) * dy;
    }
    return along > 0 && along <= (d > 0 ? d : -d);
  }

  const JumpTable& t_;
  int w_;
  Cell goal_;
  int goal_i_;
};

}  // namespace

double OctileDistance(Cell a, Cell b) {
  const int dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
  const int lo = std::min(dx, dy), hi = std::max(dx, dy);
  return (hi - lo) + kSqrt2 * lo;
}

PathPlanner::PathPlanner(const OccupancyGrid& grid, const FreeSpace* space, const JumpTable* jumps)
    : grid_(&grid),
      space_(space),
      own_jumps_(jumps ? nullptr : std::make_unique<JumpTable>(grid)),
      jumps_(jumps ? jumps : own_jumps_.get()),
      g_(grid.cell_count()),
      parent_(grid.cell_count()),
      seen_(grid.cell_count(), 0),
      closed_(grid.cell_count(), 0) {}

double PathPlanner::Heuristic(int index, Cell goal) const {
  return OctileDistance(grid_->cell_at_index(index), goal);
}

GridPath PathPlanner::Plan(Cell start, Cell goal) {
  GridPath out;
  Plan(start, goal, out);
  return out;
}

void PathPlanner::Plan(Cell start, Cell goal, GridPath& out) {
  out.cells.clear();
  out.length_cells = 0;
  out.expanded = 0;
  if (grid_->occupied(start)) {
    out.outcome = GridPath::Outcome::kStartBlocked;
    return;
  }
  if (grid_->occupied(goal)) {
    out.outcome = GridPath::Outcome::kGoalBlocked;
    return;
  }
  if (space_ && !space_->connected(start, goal)) {
    out.outcome = GridPath::Outcome::kUnreachable;
    return;
  }
  Search(start, goal, out);
}

void PathPlanner::Search(Cell start, Cell goal, GridPath& out) {
  out.cells.clear();
  out.length_cells = 0;
  out.expanded = 0;
  if (++stamp_ == 0) {  // wrapped: forget every earlier query
    std::fill(seen_.begin(), seen_.end(), 0);
    std::fill(closed_.begin(), closed_.end(), 0);
    stamp_ = 1;
  }
  const Jumps scan(*jumps_, grid_->width(), goal);
  auto free = [&](int x, int y) { return !grid_->occupied({x, y}); };
  auto can_step = [&](int x, int y, int dx, int dy) {
    return free(x + dx, y + dy) && (dx == 0 || dy == 0 || (free(x + dx, y) && free(x, y + dy)));
  };
  const bool jump = OctileDistance(start, goal) >= jps_threshold_;
  const int w = grid_->width();
  const int s = grid_->index(start), t = grid_->index(goal);
  open_.clear();
  g_[s] = 0;
  parent_[s] = -1;
  seen_[s] = stamp_;
  const double hs = Heuristic(s, goal);
  open_.push_back({hs, hs, s});

  auto relax = [&](int from, int j) {
    if (j < 0 || closed_[j] == stamp_) return;
    const Cell a = grid_->cell_at_index(from), b = grid_->cell_at_index(j);
    const double ng = g_[from] + OctileDistance(a, b);  // one straight or diagonal run
    if (seen_[j] == stamp_ && g_[j] <= ng) return;
    seen_[j] = stamp_;
    g_[j] = ng;
    parent_[j] = from;
    const double hj = OctileDistance(b, goal);
    open_.push_back({ng + hj, hj, j});
    std::push_heap(open_.begin(), open_.end(), Later{});
  };
  auto explore = [&](int from, int x, int y, int dx, int dy) {
    if (dx != 0 && dy != 0) {
      relax(from, scan.Diagonal(x, y, dx, dy));
    } else {
      relax(from, scan.Straight(x, y, dx, dy));
    }
  };

  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), Later{});
    const OpenEntry cur = open_.back();
    open_.pop_back();
    const int i = cur.index;
    if (closed_[i] == stamp_) continue;  // a stale duplicate
    closed_[i] = stamp_;
    ++out.expanded;
    if (i == t) break;
    const int x = i % w, y = i / w;
    if (!jump) {  // plain A*: the 8 neighbours, no corner cutting
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if ((dx || dy) && can_step(x, y, dx, dy)) relax(i, (y + dy) * w + x + dx);
        }
      }
      continue;
    }
    if (parent_[i] < 0) {  // the start: every direction
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx || dy) explore(i, x, y, dx, dy);
        }
      }
      continue;
    }
    const int px = parent_[i] % w, py = parent_[i] / w;
    const int dx = Sign(x - px), dy = Sign(y - py);
    if (dx != 0 && dy != 0) {
      explore(i, x, y, dx, 0);
      explore(i, x, y, 0, dy);
      explore(i, x, y, dx, dy);
    } else if (dx != 0) {
      explore(i, x, y, dx, 0);
      for (int side : {1, -1}) {
        if (free(x, y + side) && !free(x - dx, y + side)) {
          explore(i, x, y, 0, side);
          explore(i, x, y, dx, side);
        }
      }
    } else {
      explore(i, x, y, 0, dy);
      for (int side : {1, -1}) {
        if (free(x + side, y) && !free(x + side, y - dy)) {
          explore(i, x, y, side, 0);
          explore(i, x, y, side, dy);
        }
      }
    }
  }
  if (closed_[t] != stamp_) {
    out.outcome = GridPath::Outcome::kUnreachable;
    return;
  }
  out.outcome = GridPath::Outcome::kFound;
  out.length_cells = g_[t];
  // Jump points back to the start, then each run filled in cell by cell.
  chain_.clear();
  for (int i = t; i != -1; i = parent_[i]) chain_.push_back(i);
  out.cells.push_back(grid_->cell_at_index(chain_.back()));
  for (std::size_t k = chain_.size() - 1; k > 0; --k) {
    Cell c = grid_->cell_at_index(chain_[k]);
    const Cell to = grid_->cell_at_index(chain_[k - 1]);
    const int dx = Sign(to.x - c.x), dy = Sign(to.y - c.y);
    while (!(c == to)) {
      c = {c.x + dx, c.y + dy};
      out.cells.push_back(c);
    }
  }
}

}  // namespace vigil
