#include "render/source_budget.h"

#include <sys/stat.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <tuple>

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

size_t DefaultCacheLimit(const fs::path& cache_dir) {
  fs::path at = fs::absolute(cache_dir);
  std::error_code error;
  while (!fs::exists(at, error) && at.has_parent_path() && at.parent_path() != at) at = at.parent_path();
  struct statvfs fs_info {};
  if (::statvfs(at.c_str(), &fs_info) != 0) return 0;
  return static_cast<size_t>(fs_info.f_blocks) * fs_info.f_frsize / 4;
}

CacheUsage PruneCache(const fs::path& cache_dir, size_t limit_bytes,
                      const std::vector<SourceKey>& in_use) {
  CacheUsage removed;
  if (limit_bytes == 0) return removed;
  std::set<std::string> keep;
  for (const SourceKey& key : in_use) keep.insert(SourceCachePath(cache_dir, key).filename().string());
  // (access time, size, path) of every prepared source; the total of all of them.
  std::vector<std::tuple<int64_t, int64_t, size_t, fs::path>> entries;
  size_t total = 0;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(cache_dir, error)) {
    if (entry.path().extension() != ".vdtmsrc") continue;
    struct stat st {};
    if (::stat(entry.path().c_str(), &st) != 0) continue;
    total += static_cast<size_t>(st.st_size);
    if (keep.count(entry.path().filename().string()) > 0) continue;
    entries.emplace_back(st.st_atim.tv_sec, st.st_atim.tv_nsec, static_cast<size_t>(st.st_size), entry.path());
  }
  std::sort(entries.begin(), entries.end());
  for (const auto& [sec, nsec, bytes, path] : entries) {
    if (total <= limit_bytes) break;
    if (!fs::remove(path, error) || error) continue;
    total -= bytes;
    ++removed.files;
    removed.bytes += bytes;
  }
  return removed;
}

}  // namespace vdtm
