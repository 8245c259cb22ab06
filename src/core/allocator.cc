#include "core/allocator.h"

#include <cstdlib>  // defines __GLIBC__ where glibc is the C library

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace vdtm {

void KeepFreedMemoryForReuse() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // fixed, so glibc stops adjusting it
  mallopt(M_TRIM_THRESHOLD, 1 << 30);   // return memory to the system only past 1 GiB free
#endif
}

}  // namespace vdtm
