#pragma once
/// \file
/// Keeping freed memory in the process, for training loops and repeated graph builds.
///
/// By default glibc hands blocks above 128 KiB to the kernel on free (mmap threshold) and trims the heap top
/// above 128 KiB (trim threshold). A training step frees and re-allocates the same tape temporaries every step,
/// so each step page-faults them back in, and the page faults of concurrent threads serialise on the process's
/// address-space lock. Measured on 2 cores (bench_message_passing, BM_DataParallelStep): 2 threads were 1.3x
/// faster than 1 with the defaults and 1.9x faster after this call. It changes process-wide allocator settings,
/// so the library never calls it on its own: call it once at the start of a training or benchmark program.

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace dyngraph::parallel {

/// Raises glibc's mmap threshold to its maximum (32 MiB) and its trim threshold to `trim_bytes`, so freed
/// temporaries are reused instead of returned to the kernel. Returns false where this is not glibc or glibc
/// refused a setting (nothing else changes then). Not thread-safe: call before starting threads.
inline bool keep_freed_memory_in_process(int trim_bytes = 1 << 30) {
#if defined(__GLIBC__)
  return mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 && mallopt(M_TRIM_THRESHOLD, trim_bytes) == 1;
#else
  (void)trim_bytes;
  return false;
#endif
}

}  // namespace dyngraph::parallel
