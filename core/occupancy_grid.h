// OccupancyGrid: the world the robots live in, a 2-D grid of free and
// occupied cells.
//
// Cells are addressed (x, y) with y counted from the BOTTOM row, the ROS
// convention shared by map_server and patrolling_sim's graph files, so a cell
// index never needs flipping once a map is loaded. The image row r (top = 0)
// of an H-row map is grid row y = H - 1 - r.
//
//        y
//        ^  (0,H-1) ...... (W-1,H-1)
//        |    .                .
//        |  (0,0)   ......  (W-1,0)      cell (x, y) covers world
//        +---------------------------> x [ox + x*res, ox + (x+1)*res) and
//                                        [oy + y*res, oy + (y+1)*res)
//
// Occupancy is stored one byte per cell, row-major from the bottom row; the
// hot loops (signal rays, A*) read it through the flat index.
#pragma once

#include <cstdint>
#include <vector>

namespace vigil {

struct Cell {
  int x = 0;
  int y = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

struct Point {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const Point&, const Point&) = default;
};

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  // All cells free. resolution in metres per cell; origin is the world
  // position of the lower-left corner of cell (0, 0).
  OccupancyGrid(int width, int height, double resolution, Point origin = {});

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }
  Point origin() const { return origin_; }
  int cell_count() const { return width_ * height_; }

  bool contains(Cell c) const {
    return c.x >= 0 && c.y >= 0 && c.x < width_ && c.y < height_;
  }
  int index(Cell c) const { return c.y * width_ + c.x; }
  Cell cell_at_index(int i) const { return {i % width_, i / width_}; }

  // Outside the grid counts as occupied.
  bool occupied(Cell c) const { return !contains(c) || occ_[index(c)] != 0; }
  bool free(Cell c) const { return !occupied(c); }
  void set_occupied(Cell c, bool occupied) { occ_[index(c)] = occupied ? 1 : 0; }

  // Flat view, one byte per cell (1 = occupied), index(c) order.
  const std::vector<std::uint8_t>& occupancy() const { return occ_; }

  Point cell_center(Cell c) const {
    return {origin_.x + (c.x + 0.5) * resolution_,
            origin_.y + (c.y + 0.5) * resolution_};
  }
  // The cell that contains world point p; a point outside the grid (or NaN)
  // gives a cell outside it, never a wrapped one. Inline: a trial asks it for
  // every robot every step.
  Cell cell_of(Point p) const {
    return {Axis((p.x - origin_.x) / resolution_, width_), Axis((p.y - origin_.y) / resolution_, height_)};
  }

  int free_cell_count() const;

 private:
  // floor(v) clamped to [-1, size]; -1 for NaN. Clamping first keeps a NaN,
  // infinite or huge coordinate from undefined behaviour. Inside the clamp,
  // truncation plus one correction is floor: std::floor is a libm call on
  // baseline x86-64 (no SSE4.1 roundsd), and cost a fifth of a trial.
  static int Axis(double v, int size) {
    if (!(v >= -1.0)) return -1;  // also NaN
    if (v > size) return size;
    const int i = static_cast<int>(v);
    return i - (v < i);
  }

  int width_ = 0;
  int height_ = 0;
  double resolution_ = 1.0;
  Point origin_;
  std::vector<std::uint8_t> occ_;
};

}  // namespace vigil
