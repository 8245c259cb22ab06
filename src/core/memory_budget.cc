#include "core/memory_budget.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include <unistd.h>

#include "core/error.h"
#include "core/format.h"

namespace vdtm {
namespace {

std::string Gigabytes(uint64_t bytes) {
  return Format("%.1f GB", static_cast<double>(bytes) / 1e9);
}

}  // namespace

uint64_t PhysicalMemoryBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page_size = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page_size <= 0) return 0;
  uint64_t bytes = static_cast<uint64_t>(pages) * static_cast<uint64_t>(page_size);
  // cgroup v2: "max" or a byte count.
  std::ifstream limit("/sys/fs/cgroup/memory.max");
  std::string text;
  if (limit >> text && text != "max") {
    char* end = nullptr;
    const unsigned long long value = std::strtoull(text.c_str(), &end, 10);
    if (end != text.c_str() && value > 0) bytes = std::min<uint64_t>(bytes, value);
  }
  return bytes;
}

size_t DefaultMemoryBudget() {
  const uint64_t physical = PhysicalMemoryBytes();
  return physical > 0 ? static_cast<size_t>(physical / 2) : size_t{8} << 30;
}

size_t ParseByteSize(const std::string& text, const std::string& flag) {
  const auto fail = [&] {
    return InputError(flag, "expected a size such as 2G, 512M or 1.5GiB, got '" + text + "'");
  };
  size_t i = 0;
  while (i < text.size() && (std::isdigit(static_cast<unsigned char>(text[i])) || text[i] == '.')) ++i;
  if (i == 0) throw fail();
  double value = 0.0;
  try {
    size_t used = 0;
    value = std::stod(text.substr(0, i), &used);
    if (used != i) throw fail();
  } catch (const std::logic_error&) {
    throw fail();
  }
  std::string unit;
  for (char c : text.substr(i)) unit += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  double scale = 1.0;
  if (!unit.empty() && unit != "B") {
    const std::string rest = unit.substr(1);
    if (rest != "" && rest != "B" && rest != "IB") throw fail();
    switch (unit[0]) {
      case 'K': scale = 1024.0; break;
      case 'M': scale = 1024.0 * 1024; break;
      case 'G': scale = 1024.0 * 1024 * 1024; break;
      case 'T': scale = 1024.0 * 1024 * 1024 * 1024; break;
      default: throw fail();
    }
  }
  const double bytes = value * scale;
  if (!std::isfinite(bytes) || bytes < 1.0 || bytes > 1e18) throw fail();
  return static_cast<size_t>(bytes);
}

std::string FormatBytes(uint64_t bytes) {
  const double b = static_cast<double>(bytes);
  if (b >= 1e9) return Format("%.2f GB", b / 1e9);
  if (b >= 1e6) return Format("%.1f MB", b / 1e6);
  return Format("%.1f kB", b / 1e3);
}

void CheckFitsInMemory(uint64_t bytes, const std::string& flag, const std::string& request) {
  const uint64_t physical = PhysicalMemoryBytes();
  if (physical == 0 || bytes <= physical) return;
  throw InputError(flag, request + " needs about " + Gigabytes(bytes) + " of memory; this machine has " +
                             Gigabytes(physical));
}

}  // namespace vdtm
