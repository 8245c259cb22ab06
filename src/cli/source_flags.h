// --memory-budget and --cache, shared by the subcommands that render (render, flyaround, eval,
// bench, prepare; refine takes --memory-budget alone): where prepared sources are cached and
// how much of them may be resident.
#pragma once

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "core/format.h"
#include "core/memory_budget.h"
#include "importers/project.h"
#include "render/source_budget.h"
#include "render/source_store.h"
#include "render_io/project_render.h"

namespace vdtm::cli {

struct SourceFlags {
  std::string memory_budget;  // empty: DefaultMemoryBudget()
  std::string cache;          // empty: DefaultCacheDir(); "none": a private folder removed at exit
  std::string cache_limit;    // empty: DefaultCacheLimit(); "none": no limit
  std::filesystem::path temporary;

  SourceFlags() = default;
  SourceFlags(const SourceFlags&) = delete;
  SourceFlags& operator=(const SourceFlags&) = delete;
  ~SourceFlags() {
    std::error_code error;
    if (!temporary.empty()) std::filesystem::remove_all(temporary, error);
  }

  size_t Budget() const {
    return memory_budget.empty() ? DefaultMemoryBudget() : ParseByteSize(memory_budget, "--memory-budget");
  }

  std::filesystem::path CacheDir() {
    if (cache == "none") {
      if (temporary.empty()) {
        temporary = std::filesystem::temp_directory_path() /
                    ("vdtm-sources-" + std::to_string(::getpid()));
      }
      return temporary;
    }
    return cache.empty() ? DefaultCacheDir() : std::filesystem::path(cache);
  }

  // The cache folder, created (never an input or inside one: the output policy,
  // core/output_policy.h); the default folder falls back to a private one when it cannot be
  // created.
  std::filesystem::path PreparedCacheDir(const Project& project) {
    const std::filesystem::path dir = CacheDir();
    ProjectInputs(project.paths).CheckFolder(dir, "--cache");
    std::error_code error;
    std::filesystem::create_directories(dir, error);
    if (error && cache.empty()) {
      // The default folder (a read-only or foreign home, say): a private one for this run.
      std::fprintf(stderr, "vdtm: warning: %s: cannot create the source cache (%s); using a "
                           "temporary one for this run (give --cache to keep prepared sources)\n",
                   dir.string().c_str(), error.message().c_str());
      cache = "none";
      return PreparedCacheDir(project);
    }
    if (error) throw InputError(dir.string(), "cannot create the source cache: " + error.message());
    return dir;
  }

  // The store for rendering `width` x `height` frames (supersample s) of `project`: the budget
  // less the frame's reserve, in PreparedCacheDir.
  SourceStoreOptions Resolve(const Project& project, int width, int height, int supersample) {
    const std::filesystem::path dir = PreparedCacheDir(project);
    const size_t faces = project.mesh ? project.mesh->faces.size() : 0;
    const size_t vertices = project.mesh ? project.mesh->vertices.size() : 0;
    SourceStoreOptions store =
        StoreOptionsFor(Budget(), FrameReserveBytes(faces, vertices, width, height, supersample), dir);
    store.cache_limit_bytes = CacheLimit(dir);
    return store;
  }

  // --cache-limit for the cache at `dir` (0: none; a private cache needs none).
  size_t CacheLimit(const std::filesystem::path& dir) const {
    if (cache == "none" || cache_limit == "none") return 0;
    return cache_limit.empty() ? DefaultCacheLimit(dir) : ParseByteSize(cache_limit, "--cache-limit");
  }
};

// --memory-budget alone (for `refine`, which keeps no prepared sources).
inline void AddMemoryBudgetFlag(CLI::App* command, SourceFlags* flags) {
  command->add_option("--memory-budget", flags->memory_budget,
                      "Memory the command may use, e.g. 2G (default half of the machine's "
                      "memory; `vdtm info` prints it)");
}

inline void AddSourceFlags(CLI::App* command, SourceFlags* flags) {
  command->add_option("--memory-budget", flags->memory_budget,
                      "Memory for prepared sources and the frame, e.g. 2G (default half of the "
                      "machine's memory; `vdtm info` prints it)");
  command->add_option("--cache", flags->cache,
                      "Folder of prepared sources, shared by runs, eval and shards (default "
                      "$VDTM_CACHE_DIR, $XDG_CACHE_HOME/vdtm/sources or ~/.cache/vdtm/sources; "
                      "`none`: a private folder removed at exit)");
  command->add_option("--cache-limit", flags->cache_limit,
                      "Most the cache may hold, e.g. 50G: after a project's sources are added, "
                      "other projects' least recently used entries are removed down to it (this "
                      "project's never); default a quarter of its filesystem, `none`: no limit");
}

// One line on how the sources were obtained and held, for a command's summary.
inline std::string DescribeSources(const PrepareReport& report, const SourceStore::Stats& stats,
                                   const SourceStoreOptions& store_options) {
  std::string line =
      Format("sources: %zu photos, %zu prepared (%.1f MP) and %zu from the cache %s in %.2f s; "
             "budget %s, peak resident %s, %zu loads (%.0f ms), %zu evictions",
             report.names.size(), report.prepared, report.megapixels, report.cache_hits,
             store_options.cache_dir.string(), report.seconds,
             FormatBytes(store_options.budget_bytes), FormatBytes(stats.peak_resident_bytes),
             stats.loads, stats.load_ms, stats.evictions);
  if (report.pruned.files > 0) {
    line += Format("; %zu least recently used entries of other projects (%s) removed to keep "
                   "--cache-limit %s",
                   report.pruned.files, FormatBytes(report.pruned.bytes),
                   FormatBytes(store_options.cache_limit_bytes));
  }
  if (report.exposure.coarser_levels > 0) {
    line += Format("; exposure gains estimated %d mip level(s) coarser to fit --memory-budget "
                   "(they differ slightly from a larger budget's)",
                   report.exposure.coarser_levels);
  }
  return line;
}

inline std::string DescribeSources(const PrepareReport& report, const SourceStore& store) {
  std::string line = DescribeSources(report, store.stats(), store.options());
  size_t wide = 0;
  for (size_t j = 0; j < store.size(); ++j) {
    const SourceView& view = store.view(j);
    wide += !view.color.empty() && view.color[0].format == TexelFormat::kHalf;
  }
  if (wide > 0) {
    line += Format("; %zu kept as half floats (photos of more than 8 bits; --source-precision 8 "
                   "stores them in 8 bits, half the colour's memory)",
                   wide);
  }
  return line;
}

}  // namespace vdtm::cli
