// Raster: pictures of a map for people — its occupancy, and a source's
// signal as a heat map — as plain pixel arrays, top image row first (the
// grid's top row, y = H - 1), one pixel per cell. EncodePng turns one into
// PNG bytes in memory; writing them anywhere is the caller's business, so
// the report library, like the core, does no I/O.
//
// Heat maps colour free cells by RSSI on a fixed dBm scale [lo, hi] (values
// outside are clamped), so pictures of different sources compare directly.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/occupancy_grid.h"
#include "core/signal_map.h"
#include "core/status.h"

namespace vigil {

struct Raster {
  int width = 0, height = 0;
  int channels = 3;  // 1 grey, 3 RGB, 4 RGBA
  std::vector<std::uint8_t> pixels;  // row-major, top row first
};

struct HeatmapScale {
  double lo_dbm = -90.0;  // the default sensing floor
  double hi_dbm = -20.0;  // the default found threshold
};

// A dark-to-bright ramp (deep blue, purple, red, orange, pale yellow) at
// t in [0, 1] (clamped): strong signal reads as hot, as in the paper's figure.
void HeatColour(double t, std::uint8_t rgb[3]);

// Free cells white, occupied cells dark grey (RGB).
Raster OccupancyRaster(const OccupancyGrid& grid);

// RGB: occupied cells black, the source cell white. RGBA (an overlay):
// occupied cells transparent, free cells opaque.
Raster SignalRaster(const SignalMap& map, const OccupancyGrid& grid, const HeatmapScale& scale, bool overlay);

// PNG bytes of the raster (8 bits per channel); InvalidArgument for a
// raster whose size does not match its pixels.
Result<std::string> EncodePng(const Raster& raster);

}  // namespace vigil
