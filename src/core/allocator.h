// Process-wide allocator policy for rendering many frames.
#pragma once

#include <cstddef>

namespace vdtm {

// Every frame allocates a few buffers of megabytes (G-buffer, weights, output). glibc serves
// those with fresh mmap'd pages and returns freed heap tops to the system, so each frame pays a
// page fault per 4 KiB touched: on this project's VM that was 60 of the 100 ms of a 640x480 frame
// (`vdtm bench sample_project --modes exact`: 101 ms/frame with glibc's defaults, 43 ms with
// this policy). This keeps blocks up to 32 MiB (glibc's largest mmap threshold) in the heap and
// freed memory in the process for reuse. Call once at start-up, before threads start; a no-op
// with other C libraries.
void KeepFreedMemoryForReuse();

// Returns the freed heap to the system (malloc_trim): after preparing photos, whose scratch
// buffers below the mmap threshold would otherwise stay in the process (KeepFreedMemoryForReuse)
// and count against the memory budget. A no-op with other C libraries.
void ReleaseFreedMemory();

// The bytes freed but kept in the process for reuse (glibc's free chunks, mallinfo2's
// fordblks); 0 with other C libraries.
size_t FreedHeapBytes();

// Photos of 24 MP make preparation allocate and first-touch about 0.7 GB per photo; with 4 KiB
// pages the page faults were 70% of it on this project's VM (`vdtm prepare` on 4 photos of
// 24 MP: 119 ms per MP, 34.9 with transparent huge pages). glibc (2.35+) backs malloc with huge
// pages only when the tunable glibc.malloc.hugetlb=1 is set before the process starts, so this
// sets it and re-executes the program once (argv unchanged); it returns when the tunable is
// already set, when VDTM_NO_HUGEPAGES=1, or when the re-exec fails. The `vdtm` command users run
// (src/launcher) sets it before starting the program proper, which then returns here at once:
// the re-exec is for the program started by itself. A no-op with other C libraries, and
// harmless where the kernel has transparent huge pages off. Call first in main.
void UseHugePagesForLargeBuffers(char** argv);

}  // namespace vdtm
