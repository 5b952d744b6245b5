#include "server/memory_release.h"

#include <atomic>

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

}  // namespace vigil::server
