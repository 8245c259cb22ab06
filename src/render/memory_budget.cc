#include "render/memory_budget.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "core/error.h"

namespace vdtm {
namespace fs = std::filesystem;

size_t PhysicalMemoryBytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
  size_t bytes = pages > 0 && page > 0 ? static_cast<size_t>(pages) * static_cast<size_t>(page)
                                       : size_t{8} << 30;
  // cgroup v2 (containers, Slurm jobs): "max" or a byte count.
  std::ifstream limit("/sys/fs/cgroup/memory.max");
  std::string text;
  if (limit >> text && text != "max") {
    char* end = nullptr;
    const unsigned long long value = std::strtoull(text.c_str(), &end, 10);
    if (end != text.c_str() && value > 0) bytes = std::min<size_t>(bytes, value);
  }
  return bytes;
}

size_t DefaultMemoryBudget() { return PhysicalMemoryBytes() / 2; }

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
    const char prefix = unit[0];
    const std::string rest = unit.substr(1);
    if (rest != "" && rest != "B" && rest != "IB") throw fail();
    switch (prefix) {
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

fs::path DefaultCacheDir() {
  if (const char* dir = std::getenv("VDTM_CACHE_DIR"); dir != nullptr && *dir != '\0') return dir;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0') {
    return fs::path(xdg) / "vdtm" / "sources";
  }
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    return fs::path(home) / ".cache" / "vdtm" / "sources";
  }
  return fs::temp_directory_path() / "vdtm-sources";
}

size_t FrameReserveBytes(size_t faces, size_t vertices, int width, int height, int supersample) {
  const size_t s = static_cast<size_t>(std::max(1, supersample));
  const size_t pixels = static_cast<size_t>(width) * height;
  return (size_t{64} << 20) + 100 * pixels * (s * s + 1) + 80 * faces + 48 * vertices;
}

SourceStoreOptions StoreOptionsFor(size_t budget, size_t reserve, fs::path cache_dir) {
  if (reserve >= budget) {
    throw std::runtime_error("--memory-budget " + FormatBytes(budget) +
                             " does not cover the frame and the mesh alone (" +
                             FormatBytes(reserve) + "); raise --memory-budget");
  }
  SourceStoreOptions options;
  options.budget_bytes = budget - reserve;
  options.cache_dir = std::move(cache_dir);
  return options;
}

void CheckCacheOutsideInputs(const fs::path& cache_dir, const std::vector<fs::path>& inputs) {
  std::error_code error;
  const fs::path cache = fs::weakly_canonical(fs::absolute(cache_dir), error);
  for (const fs::path& input : inputs) {
    if (input.empty()) continue;
    const fs::path in = fs::weakly_canonical(fs::absolute(input), error);
    auto c = cache.begin();
    auto i = in.begin();
    for (; c != cache.end() && i != in.end() && *c == *i; ++c, ++i) {
    }
    if (i == in.end()) {
      throw InputError(cache_dir.string(), "the prepared-source cache must not lie inside an input (" +
                                               input.string() + "); choose another --cache");
    }
  }
}

CacheUsage MeasureCache(const fs::path& cache_dir) {
  CacheUsage usage;
  std::error_code error;
  if (!fs::is_directory(cache_dir, error)) return usage;
  for (const fs::directory_entry& entry : fs::directory_iterator(cache_dir, error)) {
    if (entry.path().extension() != ".vdtmsrc") continue;
    ++usage.files;
    usage.bytes += static_cast<size_t>(entry.file_size(error));
  }
  return usage;
}

}  // namespace vdtm
