#include "server/memory_release.h"

#include <atomic>
#include <cstdlib>
#include <cstring>

#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace vigil::server {

void ReleaseFreedMemory() {
#ifdef __GLIBC__
  static std::atomic<bool> trimming{false};
  if (trimming.exchange(true)) return;
  malloc_trim(0);
  trimming = false;
#endif
}

void LimitMallocArenas() {
#ifdef __GLIBC__
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables && std::strstr(tunables, "arena_max")) return;
  mallopt(M_ARENA_MAX, kMallocArenas);
#endif
}

}  // namespace vigil::server
