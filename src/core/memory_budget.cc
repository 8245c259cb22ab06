#include "core/memory_budget.h"

#include <cstdio>

#include <unistd.h>

#include "core/error.h"

namespace vdtm {
namespace {

std::string Gigabytes(uint64_t bytes) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f GB", static_cast<double>(bytes) / 1e9);
  return text;
}

}  // namespace

uint64_t PhysicalMemoryBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page_size = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page_size <= 0) return 0;
  return static_cast<uint64_t>(pages) * static_cast<uint64_t>(page_size);
}

void CheckFitsInMemory(uint64_t bytes, const std::string& flag, const std::string& request) {
  const uint64_t physical = PhysicalMemoryBytes();
  if (physical == 0 || bytes <= physical) return;
  throw InputError(flag, request + " needs about " + Gigabytes(bytes) + " of memory; this machine has " +
                             Gigabytes(physical));
}

}  // namespace vdtm
