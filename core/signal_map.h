// SignalMap: the RSSI an emitter produces in every free cell of a map.
//
// The paper's multi-wall model (eqs. 1-3, after Capulli et al. 2006):
//
//   loss(c) = 20 log10(d) + 20 log10(f) + 20 log10(4 pi / c0) + wall_loss * walls(c)
//   rssi(c) = tx_power - loss(c)
//
// d is the distance in metres between the centres of cell c and the source's
// cell, clamped below at half a cell so the source cell stays finite;
// walls(c) counts the occupied cells on the straight grid line from the
// source cell to c (see grid_line.h). Occupied cells hold NaN: no robot can
// stand there. A map is computed once per (map, source, parameters) and
// shared read-only by every trial through SignalMapCache.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "core/occupancy_grid.h"
#include "core/status.h"

namespace vigil {

struct SignalParams {
  double tx_power_dbm = 20.0;     // paper: 100 mW
  double frequency_hz = 2.4e9;    // paper: 2.4 GHz
  double wall_loss_db = 4.0;      // paper: l_j = 4 for every wall
  double min_distance_cells = 0.5;  // clamp of d, in cells (SPEC: half a cell)

  friend bool operator==(const SignalParams&, const SignalParams&) = default;
};

// Free-space path loss in dB at distance d metres (eq. 1 with no walls).
double FreeSpaceLossDb(double distance_m, double frequency_hz);

class SignalMap {
 public:
  // Fails when `source` is outside the grid or on an occupied cell.
  static Result<SignalMap> Compute(const OccupancyGrid& grid, Point source,
                                   const SignalParams& params = {});

  int width() const { return width_; }
  int height() const { return height_; }
  Cell source_cell() const { return source_; }
  const SignalParams& params() const { return params_; }

  // dBm in cell c; NaN for occupied cells and cells outside the grid.
  float rssi(Cell c) const {
    if (c.x < 0 || c.y < 0 || c.x >= width_ || c.y >= height_) return kNoSignal;
    return dbm_[static_cast<std::size_t>(c.y) * width_ + c.x];
  }
  // Occupied cells on the line from the source to c (0 for occupied c).
  int walls(Cell c) const { return walls_[static_cast<std::size_t>(c.y) * width_ + c.x]; }

  // Row-major from the bottom row, as OccupancyGrid::index.
  const std::vector<float>& values() const { return dbm_; }
  float max_dbm() const { return max_; }
  float min_dbm() const { return min_; }

  static constexpr float kNoSignal = __builtin_nanf("");

 private:
  int width_ = 0, height_ = 0;
  Cell source_;
  SignalParams params_;
  std::vector<float> dbm_;
  std::vector<std::uint16_t> walls_;
  float max_ = 0, min_ = 0;
};

// Computes each (map, source cell, parameters) once per process and hands
// out shared read-only copies. Thread-safe; concurrent first requests for
// the same key compute it once.
class SignalMapCache {
 public:
  // `map_key` names the grid (a map bundle's name); the caller guarantees a
  // key always means the same grid.
  Result<std::shared_ptr<const SignalMap>> Get(const std::string& map_key,
                                               const OccupancyGrid& grid, Point source,
                                               const SignalParams& params = {});
  int computed() const;

 private:
  using Key = std::tuple<std::string, int, int, double, double, double, double>;
  struct Entry {
    std::once_flag once;
    std::shared_ptr<const SignalMap> map;
    Status status;
  };
  mutable std::mutex mu_;
  std::map<Key, std::shared_ptr<Entry>> entries_;
  int computed_ = 0;
};

}  // namespace vigil
