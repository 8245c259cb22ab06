// The prepared-source cache of a command that renders and its share of the memory budget
// (issue 13; core/memory_budget.h): the cache's default folder, and how the budget is split
// between the frame and the sources (source_store.h).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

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

}  // namespace vdtm
