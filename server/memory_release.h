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

}  // namespace vigil::server
