// A* with jump-point pruning (JPS, Harabor & Grastien 2011), in the variant
// for grids where diagonal steps may not cut corners. Plain A* is kept as
// an option (set_jps_threshold): measured on trials, where a planned path is
// always one whose straight line is blocked, plain A* was 7x slower even for
// goals two metres away, since the detour round a wall is what it explores.
//
// Plain A* on a 300k-cell map expands most of a building to cross it; JPS
// expands only "jump points" and skips the cells in between by scanning
// rows, columns and diagonals, which is what keeps one far-corner query of
// Cumberland within its 2 ms budget. It is still A* with the octile
// heuristic and returns a shortest path; only equal-length alternatives may
// differ from plain A*'s.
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

// The occupancy grid seen by the search: outside the window is occupied.
class Walk {
 public:
  Walk(const OccupancyGrid& g, CellWindow win) : occ_(g.occupancy().data()), w_(g.width()), win_(win) {}
  bool free(int x, int y) const {
    return x >= win_.x0 && y >= win_.y0 && x <= win_.x1 && y <= win_.y1 && !occ_[y * w_ + x];
  }
  bool can_step(int x, int y, int dx, int dy) const {
    if (!free(x + dx, y + dy)) return false;
    return dx == 0 || dy == 0 || (free(x + dx, y) && free(x, y + dy));
  }

  // Scans straight along (dx,0) or (0,dy) from (x,y); returns the first
  // jump point's index, or -1 when the scan hits a wall.
  int JumpStraight(int x, int y, int dx, int dy, int goal) const {
    for (;;) {
      x += dx;
      y += dy;
      if (!free(x, y)) return -1;
      const int i = y * w_ + x;
      if (i == goal) return i;
      if (dx != 0) {
        if ((free(x, y + 1) && !free(x - dx, y + 1)) || (free(x, y - 1) && !free(x - dx, y - 1))) {
          return i;
        }
      } else {
        if ((free(x + 1, y) && !free(x + 1, y - dy)) || (free(x - 1, y) && !free(x - 1, y - dy))) {
          return i;
        }
      }
    }
  }

  // Scans diagonally; a cell is a jump point when a straight scan from it
  // along either component finds one.
  int JumpDiagonal(int x, int y, int dx, int dy, int goal) const {
    for (;;) {
      if (!can_step(x, y, dx, dy)) return -1;
      x += dx;
      y += dy;
      const int i = y * w_ + x;
      if (i == goal) return i;
      if (JumpStraight(x, y, dx, 0, goal) >= 0 || JumpStraight(x, y, 0, dy, goal) >= 0) return i;
    }
  }

  int width() const { return w_; }

 private:
  const std::uint8_t* occ_;
  int w_;
  CellWindow win_;
};

}  // namespace

double OctileDistance(Cell a, Cell b) {
  const int dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
  const int lo = std::min(dx, dy), hi = std::max(dx, dy);
  return (hi - lo) + kSqrt2 * lo;
}

PathPlanner::PathPlanner(const OccupancyGrid& grid, const FreeSpace* space)
    : grid_(&grid),
      space_(space),
      g_(grid.cell_count()),
      parent_(grid.cell_count()),
      seen_(grid.cell_count(), 0),
      closed_(grid.cell_count(), 0) {}

double PathPlanner::Heuristic(int index, Cell goal) const {
  return OctileDistance(grid_->cell_at_index(index), goal);
}

GridPath PathPlanner::Plan(Cell start, Cell goal) {
  GridPath out;
  if (grid_->occupied(start)) {
    out.outcome = GridPath::Outcome::kStartBlocked;
    return out;
  }
  if (grid_->occupied(goal)) {
    out.outcome = GridPath::Outcome::kGoalBlocked;
    return out;
  }
  if (space_ && !space_->connected(start, goal)) {
    out.outcome = GridPath::Outcome::kUnreachable;
    return out;
  }
  // Search a window around start and goal first; widen it until the path
  // found is provably shortest: any path that leaves the window is at least
  // as long as the steps from start and from goal to its outside.
  const int gw = grid_->width(), gh = grid_->height();
  for (int margin = 16;; margin *= 4) {
    const CellWindow win{std::max(0, std::min(start.x, goal.x) - margin), std::max(0, std::min(start.y, goal.y) - margin),
                     std::min(gw - 1, std::max(start.x, goal.x) + margin),
                     std::min(gh - 1, std::max(start.y, goal.y) + margin)};
    const bool whole = win.x0 == 0 && win.y0 == 0 && win.x1 == gw - 1 && win.y1 == gh - 1;
    auto exit_steps = [&](Cell c) {  // fewest steps from c to a cell outside the window
      int best = INT32_MAX;
      if (win.x0 > 0) best = std::min(best, c.x - win.x0 + 1);
      if (win.y0 > 0) best = std::min(best, c.y - win.y0 + 1);
      if (win.x1 < gw - 1) best = std::min(best, win.x1 - c.x + 1);
      if (win.y1 < gh - 1) best = std::min(best, win.y1 - c.y + 1);
      return best;
    };
    const int expanded_before = out.expanded;
    Search(start, goal, win, out);
    out.expanded += expanded_before;
    if (whole) return out;
    const double bound = static_cast<double>(exit_steps(start)) + exit_steps(goal);
    if (out.found() && out.length_cells <= bound) return out;
  }
}

void PathPlanner::Search(Cell start, Cell goal, const CellWindow& win, GridPath& out) {
  out.cells.clear();
  out.length_cells = 0;
  out.expanded = 0;
  if (++stamp_ == 0) {  // wrapped: forget every earlier query
    std::fill(seen_.begin(), seen_.end(), 0);
    std::fill(closed_.begin(), closed_.end(), 0);
    stamp_ = 1;
  }
  const Walk walk(*grid_, win);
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
      relax(from, walk.JumpDiagonal(x, y, dx, dy, t));
    } else {
      relax(from, walk.JumpStraight(x, y, dx, dy, t));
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
          if ((dx || dy) && walk.can_step(x, y, dx, dy)) relax(i, (y + dy) * w + x + dx);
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
        if (walk.free(x, y + side) && !walk.free(x - dx, y + side)) {
          explore(i, x, y, 0, side);
          explore(i, x, y, dx, side);
        }
      }
    } else {
      explore(i, x, y, 0, dy);
      for (int side : {1, -1}) {
        if (walk.free(x + side, y) && !walk.free(x + side, y - dy)) {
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
  std::vector<int> jumps;
  for (int i = t; i != -1; i = parent_[i]) jumps.push_back(i);
  std::reverse(jumps.begin(), jumps.end());
  out.cells.push_back(grid_->cell_at_index(jumps[0]));
  for (std::size_t k = 1; k < jumps.size(); ++k) {
    Cell c = grid_->cell_at_index(jumps[k - 1]);
    const Cell to = grid_->cell_at_index(jumps[k]);
    const int dx = Sign(to.x - c.x), dy = Sign(to.y - c.y);
    while (!(c == to)) {
      c = {c.x + dx, c.y + dy};
      out.cells.push_back(c);
    }
  }
}

}  // namespace vigil
