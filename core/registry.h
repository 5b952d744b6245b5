// A registry by name: a constant table of (name, function returning the
// instance), built from a .def file of one line per entry. Shared by the
// search-algorithm and patrol-strategy registries.
#pragma once

#include <span>
#include <string>

namespace vigil {

template <typename T>
struct RegistryEntry {
  const char* name;
  const T& (*get)();
};

template <typename T>
const T* FindRegistered(std::span<const RegistryEntry<T>> entries, const std::string& name) {
  for (const RegistryEntry<T>& e : entries) {
    if (name == e.name) return &e.get();
  }
  return nullptr;
}

// "a, b, c" in table order.
template <typename T>
std::string RegisteredNames(std::span<const RegistryEntry<T>> entries) {
  std::string out;
  for (const RegistryEntry<T>& e : entries) out += (out.empty() ? "" : ", ") + std::string(e.name);
  return out;
}

}  // namespace vigil
