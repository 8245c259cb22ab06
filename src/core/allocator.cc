#include "core/allocator.h"

#include <cstdlib>  // defines __GLIBC__ where glibc is the C library

#include <string>

#include "core/hugepage_tunable.h"

#if defined(__GLIBC__)
#include <malloc.h>
#include <unistd.h>
#endif

namespace vdtm {

void KeepFreedMemoryForReuse() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // fixed, so glibc stops adjusting it
  mallopt(M_TRIM_THRESHOLD, 1 << 30);   // return memory to the system only past 1 GiB free
#endif
}

void ReleaseFreedMemory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

size_t FreedHeapBytes() {
#if defined(__GLIBC__)
  return mallinfo2().fordblks;
#else
  return 0;
#endif
}

void UseHugePagesForLargeBuffers(char** argv) {
#if defined(__GLIBC__)
  std::string tunables;
  if (!HugePageTunables(std::getenv("GLIBC_TUNABLES"), std::getenv("VDTM_NO_HUGEPAGES"),
                        &tunables)) {
    return;
  }
  if (::setenv("GLIBC_TUNABLES", tunables.c_str(), 1) != 0) return;
  ::execv("/proc/self/exe", argv);
  // Not re-executed (no /proc, say): carry on with normal pages.
#else
  (void)argv;
#endif
}

}  // namespace vdtm
