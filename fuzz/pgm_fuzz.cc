// Fuzzes the PGM parser (core/pgm_image.h), P5 and P2, and turns an image
// that parses into an occupancy grid as a map's YAML would.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/map_yaml.h"
#include "core/pgm_image.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  auto image = vigil::ParsePgm(bytes, "fuzz.pgm");
  if (!image.ok()) return 0;
  vigil::MapYaml yaml;
  yaml.resolution = 0.05;
  vigil::OccupancyGrid grid = vigil::MakeOccupancyGrid(image.value(), yaml);
  (void)grid;
  return 0;
}
