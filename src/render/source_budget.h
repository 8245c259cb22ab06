// The prepared-source cache of a command that renders and its share of the memory budget
// (issue 13; core/memory_budget.h): the cache's default folder, and how the budget is split
// between the frame and the sources (source_store.h).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "render/source_cache.h"
#include "render/source_store.h"

namespace vdtm {

// $VDTM_CACHE_DIR, else $XDG_CACHE_HOME/vdtm/sources, else $HOME/.cache/vdtm/sources, else
// the system's temporary folder /vdtm-sources.
std::filesystem::path DefaultCacheDir();

// What rendering `width` x `height` frames (supersample s) on a mesh of `faces` / `vertices`
// needs besides its sources: the G-buffer and layers of a frame (about 100 bytes per rendered
// pixel), the mesh in its local copy and rasteriser (about 80 bytes per face), and 128 MiB for
// the process itself (its code, libraries, thread stacks and allocator slack: a 2 GiB budget
// peaked at 2052 MiB RSS with 64 MiB here).
size_t FrameReserveBytes(size_t faces, size_t vertices, int width, int height, int supersample);

// The store options for a total `budget` of which `reserve` goes to the frame: the sources get
// the rest. Throws std::runtime_error naming --memory-budget when the reserve alone exceeds it.
SourceStoreOptions StoreOptionsFor(size_t budget, size_t reserve, std::filesystem::path cache_dir);

// Files and bytes of prepared sources in `cache_dir` (0, 0 when it does not exist).
struct CacheUsage {
  size_t files = 0;
  size_t bytes = 0;
};
CacheUsage MeasureCache(const std::filesystem::path& cache_dir);

// The default limit of the cache at `cache_dir` (SourceStoreOptions::cache_limit_bytes): a
// quarter of the size of the filesystem it is on (of its nearest existing parent), so the
// default folder never fills a disk; 0 (no limit) when that cannot be found.
size_t DefaultCacheLimit(const std::filesystem::path& cache_dir);

// Removes prepared sources (*.vdtmsrc) from `cache_dir`, least recently used first (the access
// time ReadSourceShell sets), until the folder's prepared sources take at most `limit_bytes`;
// never one whose key is in `in_use` (a capture larger than the limit keeps all of its own).
// Files that cannot be removed are skipped. Returns what was removed.
CacheUsage PruneCache(const std::filesystem::path& cache_dir, size_t limit_bytes,
                      const std::vector<SourceKey>& in_use);

}  // namespace vdtm
