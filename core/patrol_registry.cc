// The patrol-strategy registry, generated from patrol_strategies.def.
#include "core/patrol_strategy.h"
#include "core/registry.h"

namespace vigil {

#define VIGIL_PATROL_STRATEGY(name, fn) const PatrolStrategy& fn();
#include "core/patrol_strategies.def"
#undef VIGIL_PATROL_STRATEGY

namespace {

constexpr RegistryEntry<PatrolStrategy> kStrategies[] = {
#define VIGIL_PATROL_STRATEGY(name, fn) {#name, &fn},
#include "core/patrol_strategies.def"
#undef VIGIL_PATROL_STRATEGY
};

}  // namespace

const PatrolStrategy* FindPatrolStrategy(const std::string& name) {
  return FindRegistered<PatrolStrategy>(kStrategies, name);
}

std::string PatrolStrategyNames() { return RegisteredNames<PatrolStrategy>(kStrategies); }

}  // namespace vigil
