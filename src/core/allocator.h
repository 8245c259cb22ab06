// Process-wide allocator policy for rendering many frames.
#pragma once

namespace vdtm {

// Every frame allocates a few buffers of megabytes (G-buffer, weights, output). glibc serves
// those with fresh mmap'd pages and returns freed heap tops to the system, so each frame pays a
// page fault per 4 KiB touched: on this project's VM that was 60 of the 100 ms of a 640x480 frame
// (`vdtm bench sample_project --modes exact`: 101 ms/frame with glibc's defaults, 43 ms with
// this policy). This keeps blocks up to 32 MiB (glibc's largest mmap threshold) in the heap and
// freed memory in the process for reuse. Call once at start-up, before threads start; a no-op
// with other C libraries.
void KeepFreedMemoryForReuse();

}  // namespace vdtm
