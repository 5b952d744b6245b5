// MapYaml: a ROS map_server map description, and the occupancy grid it makes.
//
// The YAML names the image and says how its grey levels become occupancy:
//   p = (maxval - v) / maxval      (negate: 0)   p = v / maxval   (negate: 1)
//   occupied if p > occupied_thresh, free if p < free_thresh, else unknown.
// vigil counts unknown cells as occupied (SPEC section 1), so the grid is
// strictly two-valued. Rotated maps (origin yaw != 0) are refused.
#pragma once

#include <string>
#include <string_view>

#include "core/occupancy_grid.h"
#include "core/pgm_image.h"
#include "core/status.h"

namespace vigil {

struct MapYaml {
  std::string image;  // as written; relative to the YAML file's folder
  int image_line = 0;  // where `image` is, for "image not found" errors
  double resolution = 0.0;
  Point origin;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
};

// Required keys: image, resolution, origin, occupied_thresh, free_thresh;
// negate defaults to 0. Errors name `source` and the line of the bad value.
Result<MapYaml> ParseMapYaml(std::string_view text, const std::string& source);

// Image rows are top-first; the grid's are bottom-first (see OccupancyGrid).
OccupancyGrid MakeOccupancyGrid(const PgmImage& image, const MapYaml& yaml);

}  // namespace vigil
