// ReleaseFreedMemory: gives the memory glibc's allocator holds free back to
// the kernel. glibc returns only the top of each heap on its own, so the
// blocks freed behind a long-lived one (a report kept, a cached table)
// stay resident: each analysis of a sweep's results, each trial table
// built, left vigild tens of MB larger than what it then held, and its RSS
// climbed with what it had served instead of levelling off at its caches.
// malloc_trim(0) walks every arena and releases the free pages inside the
// heaps too (madvise), at the cost of a walk over the free blocks: vigild
// calls it after work that allocates much and briefly, never per request.
// Thread-safe; a call while another trims returns at once. A no-op where
// the C library is not glibc.
#pragma once

namespace vigil::server {

void ReleaseFreedMemory();

// Has glibc's allocator use at most kMallocArenas arenas (its default is 8
// per core, one per thread that contends, each keeping its own free
// memory): with vigild's hundreds of REST and gRPC threads, the memory a
// burst left behind was spread over many arenas. Call it first in main,
// before any thread starts. GLIBC_TUNABLES=glibc.malloc.arena_max=N in
// the environment is left to decide instead.
inline constexpr int kMallocArenas = 2;
void LimitMallocArenas();

}  // namespace vigil::server
