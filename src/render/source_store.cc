#include "render/source_store.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "core/allocator.h"
#include "core/error.h"
#include "core/format.h"
#include "core/memory_budget.h"

namespace vdtm {

SourceStore::SourceStore(SourceStoreOptions options) : options_(std::move(options)) {}

SourceStore::Lease::~Lease() {
  if (store_ == nullptr) return;
  std::lock_guard<std::mutex> lock(store_->mutex_);
  for (int32_t j : sources_) --store_->entries_[j].pins;
}

void SourceStore::Account(long long delta) {
  stats_.resident_bytes = static_cast<size_t>(static_cast<long long>(stats_.resident_bytes) + delta);
  stats_.peak_resident_bytes = std::max(stats_.peak_resident_bytes, stats_.resident_bytes);
}

void SourceStore::Release(size_t j) {
  SourceView& view = views_[j];
  // A source prepared in this process owns its levels (heap memory, not a mapping of its file):
  // freed, they stay in the allocator's arenas until trimmed (MakeRoom does).
  for (const TexelLevel& level : view.color) freed_heap_ |= level.on_heap();
  for (TexelLevel& level : view.color) level.Release();
  for (int l = 0; l + 1 < view.depth_levels(); ++l) view.depth[l].Release();
  // The coarsest depth level was read, not mapped: the mappings go.
  view.mappings.clear();
  view.first_resident = view.color_levels();
}

void SourceStore::Evict(size_t j) {
  const size_t before = ResidentBytes(j);
  Release(j);
  Account(static_cast<long long>(ResidentBytes(j)) - static_cast<long long>(before));
  ++stats_.evictions;
}

bool SourceStore::MakeRoom(size_t incoming) {
  if (options_.budget_bytes == 0) return true;
  while (stats_.resident_bytes + incoming > options_.budget_bytes) {
    size_t victim = views_.size();
    for (size_t j = 0; j < views_.size(); ++j) {
      const SourceView& v = views_[j];
      if (entries_[j].pins > 0 || !entries_[j].key || v.first_resident == v.color_levels()) continue;
      if (victim == views_.size() || entries_[j].last_used < entries_[victim].last_used) victim = j;
    }
    if (victim == views_.size()) return false;
    Evict(victim);
  }
  // What was evicted leaves the process before anything is loaded in its place: without this,
  // the levels of sources prepared here stayed in glibc's arenas (below its mmap threshold) while
  // mapped levels arrived, and the first frame after a cold preparation of 24 photos of 24 MP
  // peaked 6 % over a 2G budget (RssAnon 538 MiB against 127 MiB warm).
  if (freed_heap_) {
    ReleaseFreedMemory();
    freed_heap_ = false;
  }
  return true;
}

size_t SourceStore::Add(SourceView view, const std::optional<SourceKey>& key) {
  std::lock_guard<std::mutex> lock(mutex_);
  VDTM_CHECK(view.first_resident == 0);
  const bool cached = has_cache() && key.has_value();
  if (cached) {
    const std::filesystem::path path = SourceCachePath(options_.cache_dir, *key);
    std::string why;
    SourceView probe;
    probe.name = view.name;
    probe.camera = view.camera;
    if (!ReadSourceShell(path, *key, &probe, &why)) WriteSourceFile(path, *key, view);
  }
  views_.push_back(std::move(view));
  entries_.push_back(Entry{cached ? key : std::nullopt, 0, ++clock_});
  const size_t j = views_.size() - 1;
  const size_t bytes = ResidentBytes(j);
  // Older sources make room first; the new one stays only in its file if that is not enough.
  if (cached && options_.budget_bytes > 0 && !MakeRoom(bytes)) {
    Release(j);
    Account(static_cast<long long>(ResidentBytes(j)));
    return j;
  }
  Account(static_cast<long long>(bytes));
  return j;
}

void SourceStore::Reserve(size_t bytes) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (has_cache()) MakeRoom(bytes);
}

bool SourceStore::AddCached(SourceView shell, const SourceKey& key, std::string* why) {
  VDTM_CHECK(has_cache());
  const std::filesystem::path path = SourceCachePath(options_.cache_dir, key);
  if (!ReadSourceShell(path, key, &shell, why)) return false;
  AddShell(std::move(shell), key);
  return true;
}

size_t SourceStore::AddShell(SourceView shell, const SourceKey& key) {
  VDTM_CHECK(has_cache() && shell.first_resident == shell.color_levels());
  std::lock_guard<std::mutex> lock(mutex_);
  views_.push_back(std::move(shell));
  entries_.push_back(Entry{key, 0, ++clock_});
  Account(static_cast<long long>(ResidentBytes(views_.size() - 1)));
  return views_.size() - 1;
}

SourceStore::Lease SourceStore::Acquire(const std::vector<std::pair<int32_t, int>>& source_levels) {
  std::lock_guard<std::mutex> lock(mutex_);
  Lease lease;
  lease.store_ = this;
  // Pin first, so that making room for one never evicts another of the same frame.
  size_t needed = 0, total = 0;
  for (const auto& [j, level] : source_levels) {
    VDTM_CHECK(j >= 0 && static_cast<size_t>(j) < views_.size());
    ++entries_[j].pins;
    entries_[j].last_used = ++clock_;
    lease.sources_.push_back(j);
    const SourceView& v = views_[j];
    total += v.BytesFrom(level) - v.BytesFrom(v.color_levels());
    if (level < v.first_resident) needed += v.BytesFrom(level) - v.BytesFrom(v.first_resident);
  }
  if (needed == 0) return lease;
  // On failure the pins go before the lock does (the lease's destructor would take the lock).
  const auto unpin = [&] {
    for (int32_t j : lease.sources_) --entries_[j].pins;
    lease.store_ = nullptr;
  };
  bool fits = MakeRoom(needed);
  if (!fits) {
    // Sources of this frame resident from finer levels than it samples (just prepared, or from
    // an earlier frame) leave memory and come back from the frame's level, unless another frame
    // reads them now.
    for (const auto& [j, level] : source_levels) {
      SourceView& v = views_[j];
      if (v.first_resident >= level || !entries_[j].key || entries_[j].pins > 1) continue;
      Evict(static_cast<size_t>(j));
      needed += v.BytesFrom(level) - v.BytesFrom(v.first_resident);
    }
    fits = MakeRoom(needed);
  }
  if (!fits) {
    unpin();
    size_t shells = 0;
    for (size_t j = 0; j < views_.size(); ++j) shells += views_[j].BytesFrom(views_[j].color_levels());
    throw std::runtime_error(
        Format("one frame needs %s of prepared sources resident at once (%zu photos at the "
               "levels it samples) and every photo keeps %s, but --memory-budget leaves %s for "
               "sources; raise --memory-budget, or lower -k, --preselect or the frame size",
               FormatBytes(total), source_levels.size(), FormatBytes(shells),
               FormatBytes(options_.budget_bytes)));
  }
  const auto start = std::chrono::steady_clock::now();
  for (const auto& [j, level] : source_levels) {
    SourceView& v = views_[j];
    if (level >= v.first_resident) continue;
    VDTM_CHECK_MSG(entries_[j].key.has_value(), "a source without a cache entry was evicted");
    const size_t before = ResidentBytes(j);
    try {
      ReadSourceLevels(SourceCachePath(options_.cache_dir, *entries_[j].key), level, &v);
    } catch (...) {
      unpin();
      throw;
    }
    Account(static_cast<long long>(ResidentBytes(j)) - static_cast<long long>(before));
    ++stats_.loads;
  }
  stats_.load_ms +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return lease;
}

size_t SourceStore::SourceBytesAvailable() const {
  if (options_.budget_bytes == 0 || !has_cache()) return std::numeric_limits<size_t>::max();
  std::lock_guard<std::mutex> lock(mutex_);
  size_t shells = 0;
  for (const SourceView& v : views_) shells += v.BytesFrom(v.color_levels());
  return shells >= options_.budget_bytes ? 0 : options_.budget_bytes - shells;
}

SourceStore::Stats SourceStore::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

}  // namespace vdtm
