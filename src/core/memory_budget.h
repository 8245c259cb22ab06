// Memory of the machine and of a command: the budget of every command that renders
// (--memory-budget, render/source_budget.h), and requests whose memory cannot exist refused
// before any work (a 32768x32768 render used to run for 24 s and end in std::bad_alloc, or the
// OOM killer).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace vdtm {

// The machine's physical memory in bytes (sysconf), or the cgroup's limit (containers, Slurm
// jobs) when lower; 0 when unknown.
uint64_t PhysicalMemoryBytes();

// Half of PhysicalMemoryBytes() (8 GiB when unknown): room for the rest of the machine and the
// page cache that makes re-reading prepared sources cheap.
size_t DefaultMemoryBudget();

// "2G", "512M", "1.5GB", "800MiB", "64k" or a plain byte count (K/M/G/T powers of 1024 with or
// without "i", "B" optional, case-insensitive). Throws InputError naming `flag` otherwise.
size_t ParseByteSize(const std::string& text, const std::string& flag);

// Human-readable byte counts ("1.90 GB", "320.5 MB", decimal units) for messages and reports.
std::string FormatBytes(uint64_t bytes);

// Throws InputError naming `flag` when `bytes` (what `request` needs, e.g. "a 32768x32768 frame")
// exceed the physical memory; does nothing when that is unknown.
void CheckFitsInMemory(uint64_t bytes, const std::string& flag, const std::string& request);

}  // namespace vdtm
