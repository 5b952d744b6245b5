// Fuzzes the ROS map_server YAML parser (core/map_yaml.h) and, for a YAML
// that parses, the grid it makes from a small fixed image: arbitrary bytes
// must give a value or an error, never a crash, leak or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/map_yaml.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto yaml = vigil::ParseMapYaml(text, "fuzz.yaml");
  if (!yaml.ok()) return 0;
  vigil::PgmImage image;
  image.width = 3;
  image.height = 2;
  image.maxval = 255;
  image.pixels = {0, 128, 255, 255, 0, 254};
  vigil::OccupancyGrid grid = vigil::MakeOccupancyGrid(image, yaml.value());
  (void)grid;
  return 0;
}
