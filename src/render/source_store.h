// The prepared sources of a renderer, within a memory budget (issue 13). Every source keeps its
// camera and its coarsest depth level resident (preselection reads them for every photo, about
// 0.2 MB each); the rest of it (colour levels, finer depth levels) lives in the disk cache
// (source_cache.h) and is loaded for the frames that sample it, only from the level a frame
// needs down, and evicted least-recently-used when the budget is reached. A frame pins what it
// reads (Acquire) until it ends; when one frame's sources cannot fit together the frame fails
// with a message naming --memory-budget.
//
// Without a cache folder every source stays resident, and the budget is not enforced: what the
// library's in-memory users (tests, refinement) get.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "render/source_cache.h"
#include "render/source_view.h"

namespace vdtm {

struct SourceStoreOptions {
  // Bytes of prepared sources resident at once; 0 = no limit.
  size_t budget_bytes = 0;
  // Where prepared sources are written and read; empty = none (everything stays resident).
  std::filesystem::path cache_dir;
  // Bytes of prepared sources the cache folder may hold after a project's sources are added
  // (PruneCache, source_budget.h): the least recently used entries of other projects go first;
  // those the run uses are never removed. 0 = no limit.
  size_t cache_limit_bytes = 0;
};

class SourceStore {
 public:
  explicit SourceStore(SourceStoreOptions options = {});

  const SourceStoreOptions& options() const { return options_; }
  bool has_cache() const { return !options_.cache_dir.empty(); }
  size_t size() const { return views_.size(); }
  const SourceView& view(size_t j) const { return views_[j]; }
  // Stable references: sources are added before frames render, never removed.
  const std::deque<SourceView>& views() const { return views_; }

  // Adds a prepared source with every level resident. With a cache and a key, writes its file
  // (unless present) and keeps it resident only while the budget allows. Not thread-safe with
  // Acquire.
  size_t Add(SourceView view, const std::optional<SourceKey>& key);
  // Adds the source `shell` (name and camera set) from its cache file, loading only its shell
  // (ReadSourceShell). Returns false, with the reason, when the entry is missing or unusable.
  bool AddCached(SourceView shell, const SourceKey& key, std::string* why);
  // Adds a shell already read by ReadSourceShell from the file of `key`.
  size_t AddShell(SourceView shell, const SourceKey& key);

  // Evicts unpinned sources, least recently used first, until `bytes` more fit in the budget
  // beside what is resident (room for photos being prepared, which the store does not hold yet).
  void Reserve(size_t bytes);

  // Pins sources for one frame; releases them when destroyed.
  class Lease {
   public:
    Lease() = default;
    Lease(Lease&& other) noexcept : store_(other.store_), sources_(std::move(other.sources_)) {
      other.store_ = nullptr;
    }
    Lease& operator=(Lease&&) = delete;
    Lease(const Lease&) = delete;
    ~Lease();

   private:
    friend class SourceStore;
    SourceStore* store_ = nullptr;
    std::vector<int32_t> sources_;
  };
  // Makes colour levels >= `level` (and the depth levels they need) of each requested source
  // resident and pins them. Throws std::runtime_error naming --memory-budget when they do not fit
  // in the budget together, InputError naming the cache file when one cannot be read.
  // Thread-safe.
  Lease Acquire(const std::vector<std::pair<int32_t, int>>& source_levels);

  struct Stats {
    size_t resident_bytes = 0;       // now
    size_t peak_resident_bytes = 0;  // the most at any time
    size_t loads = 0, evictions = 0;
    double load_ms = 0.0;  // reading levels from the cache
  };
  Stats stats() const;
  // Bytes the budget leaves for a frame's sources beside every source's shell; SIZE_MAX without
  // a budget (or without a cache, where nothing can leave memory).
  size_t SourceBytesAvailable() const;

 private:
  struct Entry {
    std::optional<SourceKey> key;
    int pins = 0;
    uint64_t last_used = 0;
  };
  size_t ResidentBytes(size_t j) const { return views_[j].BytesFrom(views_[j].first_resident); }
  // Evicts unpinned sources, least recently used first, until `incoming` more bytes fit; returns
  // whether they do.
  bool MakeRoom(size_t incoming);
  void Evict(size_t j);    // Release, accounted
  void Release(size_t j);  // drops every level but the coarsest depth level
  void Account(long long delta);

  SourceStoreOptions options_;
  std::deque<SourceView> views_;
  std::vector<Entry> entries_;
  mutable std::mutex mutex_;
  uint64_t clock_ = 0;
  bool freed_heap_ = false;  // Release freed owned levels since the last trim
  Stats stats_;
};

}  // namespace vdtm
