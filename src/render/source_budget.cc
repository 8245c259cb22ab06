#include "render/source_budget.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "core/error.h"
#include "core/memory_budget.h"

namespace vdtm {
namespace fs = std::filesystem;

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
  return (size_t{128} << 20) + 100 * pixels * (s * s + 1) + 80 * faces + 48 * vertices;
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
