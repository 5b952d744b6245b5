// The obstacle-goal rule of the paper (section 2.5): a search goal that lies
// in an obstacle is moved along the robot->goal direction to the first free
// cell beyond the obstacle.
//
// vigil reads "free" as "free and reachable by this robot" (a free pocket
// behind a wall it can never enter is no better than the wall), marches the
// ray in half-cell steps, and, when the ray leaves the map before finding
// such a cell, falls back to the last reachable cell on the way from the
// robot to the goal (possibly the robot's own cell).
#pragma once

#include "core/free_space.h"
#include "core/occupancy_grid.h"

namespace vigil {

// `from` is the robot's position, inside the free cell `from_cell`.
Cell ResolveGoal(const OccupancyGrid& grid, const FreeSpace& space, Point from, Cell from_cell,
                 Point goal);

}  // namespace vigil
