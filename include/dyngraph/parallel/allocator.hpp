#pragma once
/// \file
/// Keeping freed memory in the process, for training loops and repeated graph builds.
///
/// By default glibc hands blocks above 128 KiB to the kernel on free (mmap threshold) and trims the heap top
/// above 128 KiB (trim threshold). A training step frees and re-allocates the same tape temporaries every step,
/// so each step page-faults them back in, and the page faults of concurrent threads serialise on the process's
/// address-space lock. Measured on 2 cores (bench_message_passing, BM_DataParallelStep): 2 threads were 1.3x
/// faster than 1 with the defaults and 1.9x faster after this call. Threads other than the main one allocate
/// from their own arenas, whose heaps glibc unmaps whenever they become free whatever the trim threshold, so a
/// worker thread page-faults its whole working set back in every pass: the call also puts every thread on the
/// main arena (M_ARENA_MAX = 1). Measured with `progd bench --scenes 2` (two scenes at once, paper-sized; then spelt `--threads 2`): 55.6 k
/// page faults per round and 4x the CPU time per scene of one thread before, no page faults per round and 1.1x
/// after (docs/performance.md). It changes process-wide allocator settings, so the library never calls it on its
/// own: call it once at the start of a training or benchmark program.

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace dyngraph::parallel {

/// Raises glibc's mmap threshold to its maximum (32 MiB) and its trim threshold to `trim_bytes`, and limits the
/// arenas to the main one, so freed temporaries are reused instead of returned to the kernel. Returns false
/// where this is not glibc or glibc refused a setting (the settings before it stay). Not thread-safe: call
/// before starting threads.
inline bool keep_freed_memory_in_process(int trim_bytes = 1 << 30) {
#if defined(__GLIBC__)
  return mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, trim_bytes) == 1 &&
         mallopt(M_ARENA_MAX, 1) == 1;
#else
  (void)trim_bytes;
  return false;
#endif
}

}  // namespace dyngraph::parallel
