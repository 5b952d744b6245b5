// The search-algorithm registry, generated from search_algorithms.def so
// that registering an algorithm is one line there.
#include "core/registry.h"
#include "core/search_algorithm.h"

namespace vigil {

#define VIGIL_SEARCH_ALGORITHM(name, fn) const SearchAlgorithm& fn();
#include "core/search_algorithms.def"
#undef VIGIL_SEARCH_ALGORITHM

namespace {

constexpr RegistryEntry<SearchAlgorithm> kAlgorithms[] = {
#define VIGIL_SEARCH_ALGORITHM(name, fn) {#name, &fn},
#include "core/search_algorithms.def"
#undef VIGIL_SEARCH_ALGORITHM
};

}  // namespace

const SearchAlgorithm* FindSearchAlgorithm(const std::string& name) {
  return FindRegistered<SearchAlgorithm>(kAlgorithms, name);
}

std::string SearchAlgorithmNames() { return RegisteredNames<SearchAlgorithm>(kAlgorithms); }

}  // namespace vigil
