#include "core/map_yaml.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <optional>

namespace vigil {
namespace {

std::string At(const std::string& source, const YAML::Mark& m) {
  // yaml-cpp counts lines from 0; people count from 1.
  return source + ":" + std::to_string(m.line + 1) + ": ";
}

std::optional<double> AsDouble(const YAML::Node& n) {
  try {
    double v = n.as<double>();
    if (!std::isfinite(v)) return std::nullopt;
    return v;
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

}  // namespace

Result<MapYaml> ParseMapYaml(std::string_view text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument(At(source, e.mark) + "not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) {
    return Status::InvalidArgument(source + ": expected a YAML mapping with keys image, "
                                   "resolution, origin, occupied_thresh, free_thresh");
  }
  for (const char* key : {"image", "resolution", "origin", "occupied_thresh", "free_thresh"}) {
    if (!root[key]) return Status::InvalidArgument(source + ": missing required key '" + key + "'");
  }

  MapYaml y;
  const YAML::Node image = root["image"];
  if (!image.IsScalar() || image.Scalar().empty()) {
    return Status::InvalidArgument(At(source, image.Mark()) + "'image' must be a file name");
  }
  y.image = image.Scalar();
  y.image_line = image.Mark().line + 1;

  const YAML::Node res = root["resolution"];
  auto r = AsDouble(res);
  if (!res.IsScalar() || !r || *r <= 0) {
    return Status::InvalidArgument(At(source, res.Mark()) +
                                   "'resolution' must be a positive number of metres per cell");
  }
  y.resolution = *r;

  const YAML::Node origin = root["origin"];
  if (!origin.IsSequence() || origin.size() != 3) {
    return Status::InvalidArgument(At(source, origin.Mark()) +
                                   "'origin' must be a list [x, y, yaw]");
  }
  double o[3];
  for (int i = 0; i < 3; ++i) {
    auto v = AsDouble(origin[i]);
    if (!v) return Status::InvalidArgument(At(source, origin.Mark()) + "'origin' must hold three numbers");
    o[i] = *v;
  }
  if (o[2] != 0.0) {
    return Status::InvalidArgument(At(source, origin.Mark()) +
                                   "'origin' yaw must be 0: rotated maps are not supported");
  }
  y.origin = {o[0], o[1]};

  for (auto [key, dst] : {std::pair{"occupied_thresh", &y.occupied_thresh},
                          std::pair{"free_thresh", &y.free_thresh}}) {
    const YAML::Node n = root[key];
    auto v = AsDouble(n);
    if (!n.IsScalar() || !v || *v < 0 || *v > 1) {
      return Status::InvalidArgument(At(source, n.Mark()) + "'" + key +
                                     "' must be a number between 0 and 1");
    }
    *dst = *v;
  }
  if (y.free_thresh > y.occupied_thresh) {
    return Status::InvalidArgument(At(source, root["free_thresh"].Mark()) +
                                   "'free_thresh' must not exceed 'occupied_thresh'");
  }

  if (const YAML::Node neg = root["negate"]) {
    auto v = AsDouble(neg);
    if (!neg.IsScalar() || !v || (*v != 0 && *v != 1)) {
      return Status::InvalidArgument(At(source, neg.Mark()) + "'negate' must be 0 or 1");
    }
    y.negate = *v == 1;
  }
  return y;
}

OccupancyGrid MakeOccupancyGrid(const PgmImage& image, const MapYaml& yaml) {
  OccupancyGrid grid(image.width, image.height, yaml.resolution, yaml.origin);
  const double maxval = image.maxval;
  for (int row = 0; row < image.height; ++row) {
    const int y = image.height - 1 - row;
    for (int x = 0; x < image.width; ++x) {
      const double v = image.at(x, row);
      const double p = yaml.negate ? v / maxval : (maxval - v) / maxval;
      const bool free = p < yaml.free_thresh;  // unknown counts as occupied
      grid.set_occupied({x, y}, !free);
    }
  }
  return grid;
}

}  // namespace vigil
