// Heat-map pictures of a SignalMap, for people to look at.
//
// Free cells are coloured by RSSI on a fixed dBm scale [lo, hi] (values
// outside are clamped), so pictures of different sources compare directly;
// occupied cells are black and the source cell is marked white. PNG is
// report/raster.h's picture; PGM is written by hand (it is a header and bytes).
#pragma once

#include <string>

#include "core/occupancy_grid.h"
#include "core/signal_map.h"
#include "core/status.h"
#include "report/raster.h"

namespace vigil {

// Writes `path` as PNG or PGM, by its extension (.png / .pgm).
Status WriteHeatmap(const SignalMap& map, const OccupancyGrid& grid, const HeatmapScale& scale,
                    const std::string& path);

// The raw values as CSV: '#' header comments with the geometry, then one row
// per grid row, top row first, one column per x; occupied cells are empty.
Status WriteSignalCsv(const SignalMap& map, const OccupancyGrid& grid,
                      const std::string& header_comment, const std::string& path);

}  // namespace vigil
