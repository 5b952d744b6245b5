// Fuzzes the scenario file parser (NAME.json, core/map_file_set.h).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/map_file_set.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto scenario = vigil::ParseMapScenario(text, "fuzz.json");
  (void)scenario;
  return 0;
}
