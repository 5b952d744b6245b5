// WalkStep: one step of a robot along a path of points, the movement rule
// of docs/MODEL.md (up to `speed` metres along the path; reaching the end
// of the path ends the step's movement).
//
// Shared by the trial, which walks robots step by step, and by TrialWorld,
// which walks every patrol route once ahead of time so that a trial can
// replay the positions instead of computing them. Both must produce the
// same bits, so there is one definition.
#pragma once

#include <cmath>

#include "core/occupancy_grid.h"

namespace vigil {

struct PathWalk {
  const Point* path = nullptr;
  // steps[i] = |path[i] - path[i-1]| > 0 for 1 <= i < n, computed as below
  // (sqrt(dx*dx + dy*dy)), and steps[n] = +infinity; or null, when the
  // legs are measured as they are walked.
  const double* steps = nullptr;
  int n = 0;
  int i = 0;              // the next point to reach
  bool at_point = false;  // the walker stands exactly on path[i - 1]
  bool done() const { return path == nullptr || i >= n; }
};

// Moves `pos` up to `speed` metres along w (not done()). Each leg is
// measured as sqrt(dx*dx + dy*dy) from where the walker stands to the next
// point; a leg that starts on a path point has that length in w.steps, so
// after the first leg of a step a walk with steps only subtracts, and
// `left` goes through the same subtractions either way.
inline Point WalkStep(PathWalk& w, Point pos, double speed) {
  double left = speed;
  const Point* path = w.path;
  const double* steps = w.steps;
  int i = w.i;
  if (!(w.at_point && steps)) {
    // The first leg, from wherever the walker stands; without steps every
    // leg goes this way.
    while (true) {
      const Point q = path[i];
      const double dx = q.x - pos.x, dy = q.y - pos.y;
      const double d = std::sqrt(dx * dx + dy * dy);
      if (!(d <= left)) {
        w.i = i;
        w.at_point = false;
        return {pos.x + dx / d * left, pos.y + dy / d * left};
      }
      pos = q;
      left -= d;
      ++i;
      if (steps || !(left > 0) || i >= w.n) break;
    }
  }
  if (steps) {
    // The walker stands on path[i - 1]. Legs are longer than 0, so a leg
    // fits only while distance is left, and steps[n] = infinity ends the
    // walk at the path's end.
    while (steps[i] <= left) left -= steps[i++];
    if (left > 0 && i < w.n) {
      // The last leg, part way: steps[i] is this leg's sqrt.
      const Point from = path[i - 1], q = path[i];
      const double dx = q.x - from.x, dy = q.y - from.y, d = steps[i];
      w.i = i;
      w.at_point = false;
      return {from.x + dx / d * left, from.y + dy / d * left};
    }
    pos = path[i - 1];
  }
  w.i = i;
  w.at_point = true;
  return pos;
}

}  // namespace vigil
