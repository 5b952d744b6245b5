// Fuzzes the sweep spec (core/sweep_spec.h): validation with a map lookup
// like vigild's, then, for a spec that passes, the plan and the decoding of
// its first, middle and last trial (the mixed-radix index arithmetic).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/sweep_spec.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view json(reinterpret_cast<const char*>(data), size);
  vigil::MapSourcesLookup maps = [](const std::string& map) -> std::optional<std::vector<std::string>> {
    if (map == "example") return std::vector<std::string>{"s1", "s2"};
    if (map == "grid") return std::vector<std::string>{"centre"};
    return std::nullopt;
  };
  vigil::SweepLimits limits;
  limits.max_trials = 100'000;
  auto spec = vigil::ParseSweepSpec(json, maps, limits);
  if (!spec.ok()) return 0;
  vigil::SweepPlan plan(std::move(spec).value());
  if (plan.size() == 0) return 0;
  for (std::uint64_t i : {std::uint64_t{0}, plan.size() / 2, plan.size() - 1}) {
    vigil::SweepTrial trial = plan.Trial(i);
    (void)trial;
  }
  return 0;
}
