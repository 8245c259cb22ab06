// The memory budget of a command that renders and the folder of its prepared-source cache
// (issue 13): the defaults, parsing, and how the budget is split between the frame and the
// sources (source_store.h).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "render/source_store.h"

namespace vdtm {

// The machine's physical memory in bytes (sysconf), or the cgroup's limit when lower.
size_t PhysicalMemoryBytes();
// Half of PhysicalMemoryBytes(): room for the rest of the machine and the page cache that makes
// re-reading prepared sources cheap.
size_t DefaultMemoryBudget();

// "2G", "512M", "1.5GB", "800MiB", "64k" or a plain byte count (K/M/G/T powers of 1024 with or
// without "i", "B" optional, case-insensitive). Throws InputError naming `flag` otherwise.
size_t ParseByteSize(const std::string& text, const std::string& flag);

// $VDTM_CACHE_DIR, else $XDG_CACHE_HOME/vdtm/sources, else $HOME/.cache/vdtm/sources, else
// the system's temporary folder /vdtm-sources.
std::filesystem::path DefaultCacheDir();

// What rendering `width` x `height` frames (supersample s) on a mesh of `faces` / `vertices`
// needs besides its sources: the G-buffer and layers of a frame (about 100 bytes per rendered
// pixel), the mesh in its local copy and rasteriser (about 80 bytes per face), and 64 MiB for
// the process itself.
size_t FrameReserveBytes(size_t faces, size_t vertices, int width, int height, int supersample);

// The store options for a total `budget` of which `reserve` goes to the frame: the sources get
// the rest. Throws std::runtime_error naming --memory-budget when the reserve alone exceeds it.
SourceStoreOptions StoreOptionsFor(size_t budget, size_t reserve, std::filesystem::path cache_dir);

// Throws InputError when `cache_dir` is, or lies inside, one of `inputs` (photos, masks, model,
// mesh): vdtm never writes into its inputs.
void CheckCacheOutsideInputs(const std::filesystem::path& cache_dir,
                             const std::vector<std::filesystem::path>& inputs);

// Files and bytes of prepared sources in `cache_dir` (0, 0 when it does not exist).
struct CacheUsage {
  size_t files = 0;
  size_t bytes = 0;
};
CacheUsage MeasureCache(const std::filesystem::path& cache_dir);

}  // namespace vdtm
