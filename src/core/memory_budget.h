// Requests whose memory cannot exist are refused before any work: a 32768x32768 render used to
// run for 24 s and end in std::bad_alloc (or the OOM killer).
#pragma once

#include <cstdint>
#include <string>

namespace vdtm {

// The machine's physical memory in bytes (sysconf), 0 when unknown.
uint64_t PhysicalMemoryBytes();

// Throws InputError naming `flag` when `bytes` (what `request` needs, e.g. "a 32768x32768 frame")
// exceed the physical memory; does nothing when that is unknown.
void CheckFitsInMemory(uint64_t bytes, const std::string& flag, const std::string& request);

}  // namespace vdtm
