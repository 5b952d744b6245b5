// Fuzzes the patrolling_sim `.graph` parser (core/patrol_graph.h).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/patrol_graph.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto graph = vigil::ParsePatrolGraph(text, "fuzz.graph", vigil::Point{-1.5, 2.25});
  (void)graph;
  return 0;
}
