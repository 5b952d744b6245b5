#include "core/signal_map.h"

#include <cmath>
#include <numbers>

#include "core/grid_line.h"

namespace vigil {
namespace {

constexpr double kSpeedOfLight = 299792458.0;  // m/s

}  // namespace

double FreeSpaceLossDb(double distance_m, double frequency_hz) {
  return 20.0 * std::log10(distance_m) + 20.0 * std::log10(frequency_hz) +
         20.0 * std::log10(4.0 * std::numbers::pi / kSpeedOfLight);
}

Result<SignalMap> SignalMap::Compute(const OccupancyGrid& grid, Point source,
                                     const SignalParams& params) {
  const Cell s = grid.cell_of(source);
  if (!grid.contains(s)) {
    return Status::InvalidArgument("source (" + std::to_string(source.x) + ", " +
                                   std::to_string(source.y) + ") lies outside the map");
  }
  if (grid.occupied(s)) {
    return Status::InvalidArgument("source (" + std::to_string(source.x) + ", " +
                                   std::to_string(source.y) + ") lies on an occupied cell");
  }
  SignalMap m;
  m.width_ = grid.width();
  m.height_ = grid.height();
  m.source_ = s;
  m.params_ = params;
  m.dbm_.assign(grid.cell_count(), kNoSignal);
  m.walls_.assign(grid.cell_count(), 0);

  const double res = grid.resolution();
  const double min_d = params.min_distance_cells * res;
  // Everything in eq. 1 but the distance and walls is one constant.
  const double constant_db = params.tx_power_dbm - FreeSpaceLossDb(1.0, params.frequency_hz);
  const std::uint8_t* occ = grid.occupancy().data();
  const int w = grid.width();

  float lo = INFINITY, hi = -INFINITY;
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (occ[i]) continue;
      int walls = 0;
      ForEachLineCell(s, Cell{x, y}, [&](int cx, int cy) { walls += occ[cy * w + cx]; });
      const double dx = (x - s.x) * res, dy = (y - s.y) * res;
      const double d = std::max(std::sqrt(dx * dx + dy * dy), min_d);
      const double rssi = constant_db - 20.0 * std::log10(d) - params.wall_loss_db * walls;
      const float v = static_cast<float>(rssi);
      m.dbm_[i] = v;
      m.walls_[i] = static_cast<std::uint16_t>(std::min(walls, 65535));
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  m.min_ = lo;
  m.max_ = hi;
  return m;
}

Result<std::shared_ptr<const SignalMap>> SignalMapCache::Get(const std::string& map_key,
                                                             const OccupancyGrid& grid,
                                                             Point source,
                                                             const SignalParams& params) {
  const Cell c = grid.cell_of(source);
  const Key key{map_key, c.x, c.y, params.tx_power_dbm, params.frequency_hz,
                params.wall_loss_db, params.min_distance_cells};
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard lock(mu_);
    auto& slot = entries_[key];
    if (!slot) slot = std::make_shared<Entry>();
    entry = slot;
  }
  std::call_once(entry->once, [&] {
    Result<SignalMap> m = SignalMap::Compute(grid, grid.cell_center(c), params);
    if (m.ok()) {
      entry->map = std::make_shared<const SignalMap>(std::move(m).value());
    } else {
      entry->status = m.status();
    }
    std::lock_guard lock(mu_);
    ++computed_;
  });
  if (!entry->map) return entry->status;
  return entry->map;
}

int SignalMapCache::computed() const {
  std::lock_guard lock(mu_);
  return computed_;
}

}  // namespace vigil
