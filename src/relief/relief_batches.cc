#include "relief/relief_batches.h"

#include <algorithm>
#include <limits>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/error.h"
#include "core/stopwatch.h"
#include "relief/relief.h"

namespace vdtm {
namespace {

constexpr size_t kNever = std::numeric_limits<size_t>::max();

// A key photo and its neighbours, sorted: the pyramids its search reads.
std::vector<int> SetOf(const std::vector<std::vector<int>>& neighbours, int key) {
  std::vector<int> set = neighbours[static_cast<size_t>(key)];
  set.push_back(key);
  std::sort(set.begin(), set.end());
  set.erase(std::unique(set.begin(), set.end()), set.end());
  return set;
}

size_t FinestPixels(const StereoShell& shell) {
  return static_cast<size_t>(shell.cameras[0].intrinsics.width) * shell.cameras[0].intrinsics.height;
}

// A key photo's search and its depth map (none without neighbours: nothing is searched).
size_t KeySearchBytes(const StereoInputs& in, int key, const ReliefOptions& options) {
  if (in.neighbours[static_cast<size_t>(key)].empty()) return 0;
  return SearchBytes(FinestPixels(in.shells[static_cast<size_t>(key)]), options);
}
size_t KeyMapBytes(const StereoInputs& in, int key) {
  if (in.neighbours[static_cast<size_t>(key)].empty()) return 0;
  return 4 * FinestPixels(in.shells[static_cast<size_t>(key)]);
}

// Key photos a batch takes per thread, at most, when they fit: a thread that finishes its search
// early takes the next one instead of waiting for the batch's slowest.
constexpr size_t kKeysPerThread = 4;

// What a batch of `keys` holds beside pyramids: the depth maps, and the searches of as many at
// once as there are threads (the largest ones), then the votes cast one key photo after another
// (a float per vertex while casting, up to 8 bytes a vertex of votes per key photo).
size_t WorkBytes(const StereoInputs& in, const std::vector<int>& keys, size_t vertices, const ReliefOptions& options) {
  std::vector<size_t> searches;
  size_t maps = 0;
  for (int k : keys) searches.push_back(KeySearchBytes(in, k, options)), maps += KeyMapBytes(in, k);
  std::sort(searches.rbegin(), searches.rend());
  const size_t threads = static_cast<size_t>(tbb::this_task_arena::max_concurrency());
  size_t search = 0;
  for (size_t i = 0; i < std::min(threads, searches.size()); ++i) search += searches[i];
  return std::max(search, (8 * keys.size() + 4) * vertices) + maps;
}

struct Plan {
  std::vector<int> keys, need;
  size_t bytes = 0;  // fixed + the needed pyramids + one photo decoded + the work
  size_t decode = 0;  // bytes of the largest needed photo not resident
};

class Scheduler {
 public:
  Scheduler(const StereoInputs& in, const StereoOutputs& out, const ReliefOptions& options, size_t budget,
            size_t fixed, ReliefMemory* memory)
      : in_(in), out_(out), options_(options), budget_(budget), fixed_(fixed), memory_(memory),
        order_(KeyOrder(in.neighbours)), uses_(in.shells.size()), next_(in.shells.size(), 0),
        resident_(in.shells.size()), threads_(tbb::this_task_arena::max_concurrency()) {
    for (size_t pos = 0; pos < order_.size(); ++pos) {
      for (int p : SetOf(in.neighbours, order_[pos])) uses_[static_cast<size_t>(p)].push_back(pos);
    }
  }

  BatchReport Run() {
    for (size_t pos = 0; pos < order_.size();) {
      const Plan plan = PlanAt(pos);
      const int slots = MakeRoom(plan, pos);
      Load(plan, slots);
      SearchAndCast(plan);
      pos += plan.keys.size();
      DropUnneeded(pos);
      ++report_.batches;
      report_.most_keys = std::max(report_.most_keys, static_cast<int>(plan.keys.size()));
      report_.planned_bytes = std::max(report_.planned_bytes, plan.bytes);
    }
    return report_;
  }

 private:
  size_t NextUse(size_t photo, size_t pos) {
    const std::vector<size_t>& uses = uses_[photo];
    while (next_[photo] < uses.size() && uses[next_[photo]] < pos) ++next_[photo];
    return next_[photo] < uses.size() ? uses[next_[photo]] : kNever;
  }

  // Up to kKeysPerThread key photos a thread from `pos`, while they fit in the budget (the first
  // always does: SearchInBatches' precondition).
  Plan PlanAt(size_t pos) {
    Plan plan;
    const size_t most = kKeysPerThread * static_cast<size_t>(threads_);
    while (pos + plan.keys.size() < order_.size() && plan.keys.size() < most) {
      const int key = order_[pos + plan.keys.size()];
      Plan next = plan;
      next.keys.push_back(key);
      const std::vector<int> set = SetOf(in_.neighbours, key);
      std::vector<int> merged;
      std::set_union(plan.need.begin(), plan.need.end(), set.begin(), set.end(), std::back_inserter(merged));
      next.need = std::move(merged);
      size_t pyramids = 0;
      next.decode = 0;
      for (int p : next.need) {
        pyramids += in_.shells[static_cast<size_t>(p)].PyramidBytes();
        if (!resident_[static_cast<size_t>(p)]) next.decode = std::max(next.decode, in_.shells[static_cast<size_t>(p)].DecodeBytes());
      }
      next.bytes = fixed_ + pyramids + next.decode + WorkBytes(in_, next.keys, out_.local_vertices.size(), options_);
      if (!plan.keys.empty() && budget_ > 0 && next.bytes > budget_) break;
      plan = std::move(next);
    }
    return plan;
  }

  void Drop(size_t photo) {
    const size_t bytes = StereoViewBytes(*resident_[photo]);
    resident_[photo].reset();
    memory_->Release(bytes);
  }

  // Within the budget: the pyramids the batch does not need stay while there is room, the one
  // needed soonest first; then the votes in memory; the rest of the room decodes photos at once.
  int MakeRoom(const Plan& plan, size_t pos) {
    if (budget_ == 0) return threads_;
    size_t room = budget_ - std::min(budget_, plan.bytes), kept = 0;
    std::vector<std::pair<size_t, size_t>> others;  // next use, photo
    for (size_t p = 0; p < resident_.size(); ++p) {
      if (resident_[p] && !std::binary_search(plan.need.begin(), plan.need.end(), static_cast<int>(p))) {
        others.emplace_back(NextUse(p, pos), p);
      }
    }
    std::sort(others.begin(), others.end());
    for (const auto& [use, p] : others) {
      const size_t bytes = StereoViewBytes(*resident_[p]);
      if (kept + bytes <= room) {
        kept += bytes;
      } else {
        Drop(p);
      }
    }
    const size_t before = out_.votes->ResidentBytes();
    out_.votes->SpillDownTo(room - kept);
    memory_->Release(before - out_.votes->ResidentBytes());
    if (plan.decode == 0) return 1;
    const size_t left = room - kept - out_.votes->ResidentBytes() + plan.decode;
    return static_cast<int>(std::clamp<size_t>(left / plan.decode, 1, static_cast<size_t>(threads_)));
  }

  void Load(const Plan& plan, int slots) {
    std::vector<int> missing;
    size_t bytes = 0;
    for (int p : plan.need) {
      if (!resident_[static_cast<size_t>(p)]) missing.push_back(p), bytes += in_.shells[static_cast<size_t>(p)].PyramidBytes();
    }
    if (missing.empty()) return;
    const Stopwatch watch;
    const size_t decoding = static_cast<size_t>(std::min<int>(slots, static_cast<int>(missing.size()))) * plan.decode;
    memory_->Add(bytes + decoding);
    std::vector<StereoView> views = LoadStereoViews(in_.project, missing, in_.mesh, in_.frame, options_.stereo_size,
                                                    options_.levels, slots);
    memory_->Release(decoding);
    for (size_t i = 0; i < missing.size(); ++i) {
      const size_t p = static_cast<size_t>(missing[i]);
      VDTM_CHECK_MSG(StereoViewBytes(views[i]) == in_.shells[p].PyramidBytes(), "a pyramid differs from its shell");
      resident_[p] = std::make_unique<StereoView>(std::move(views[i]));
    }
    report_.loads += missing.size();
    report_.seconds_load += watch.Seconds();
  }

  void SearchAndCast(const Plan& plan) {
    const size_t vertices = out_.local_vertices.size();
    std::vector<ReliefDepthMap> maps(plan.keys.size());
    size_t map_bytes = 0;
    for (int k : plan.keys) map_bytes += KeyMapBytes(in_, k);
    memory_->Add(map_bytes);
    // One search per thread at once (WorkBytes counts as many), each accounted while it runs.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, plan.keys.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i < r.end(); ++i) {
        const size_t k = static_cast<size_t>(plan.keys[i]);
        if (in_.neighbours[k].empty()) continue;
        std::vector<const StereoView*> nbrs;
        for (int j : in_.neighbours[k]) nbrs.push_back(resident_[static_cast<size_t>(j)].get());
        const size_t search = KeySearchBytes(in_, plan.keys[i], options_);
        memory_->Add(search);
        // Isolated: a thread waiting inside the search's own parallel loops must not start
        // another key photo's search (more searches at once than the plan allows for).
        tbb::this_task_arena::isolate([&] { maps[i] = SearchReliefDepth(*resident_[k], nbrs, in_.band, options_.search); });
        memory_->Release(search);
      }
    });
    for (size_t i = 0; i < plan.keys.size(); ++i) {
      const int k = plan.keys[i];
      report_.searched += maps[i].searched;
      report_.confident += maps[i].confident;
      memory_->Add(4 * vertices);
      const size_t before = out_.votes->ResidentBytes();
      CastVotes(out_.grid, out_.local_vertices, resident_[static_cast<size_t>(k)]->levels[0], maps[i],
                static_cast<uint32_t>(k), options_.fusion, out_.evidence, out_.votes);
      memory_->Add(out_.votes->ResidentBytes() - before);
      memory_->Release(4 * vertices + KeyMapBytes(in_, k));
      maps[i] = ReliefDepthMap();
    }
  }

  void DropUnneeded(size_t pos) {
    for (size_t p = 0; p < resident_.size(); ++p) {
      if (resident_[p] && NextUse(p, pos) == kNever) Drop(p);
    }
  }

  const StereoInputs& in_;
  const StereoOutputs& out_;
  const ReliefOptions& options_;
  const size_t budget_, fixed_;
  ReliefMemory* memory_;
  const std::vector<int> order_;
  std::vector<std::vector<size_t>> uses_;  // per photo, the positions in order_ that read it
  std::vector<size_t> next_;               // per photo, the first of uses_ not yet passed
  std::vector<std::unique_ptr<StereoView>> resident_;
  const int threads_;
  BatchReport report_;
};

}  // namespace

void ReliefMemory::Add(size_t bytes) {
  const size_t now = now_ += bytes;
  size_t peak = peak_;
  while (now > peak && !peak_.compare_exchange_weak(peak, now)) {
  }
}

std::vector<int> KeyOrder(const std::vector<std::vector<int>>& neighbours) {
  const size_t n = neighbours.size();
  std::vector<std::vector<int>> sets(n), users(n);
  for (size_t k = 0; k < n; ++k) {
    sets[k] = SetOf(neighbours, static_cast<int>(k));
    for (int p : sets[k]) users[static_cast<size_t>(p)].push_back(static_cast<int>(k));
  }
  std::vector<uint8_t> done(n, 0);
  std::vector<int> order, overlap(n, 0), touched;
  size_t lowest = 0;
  for (int previous = -1; order.size() < n;) {
    int best = -1;
    if (previous >= 0) {
      // Only photos that share a pyramid with the previous key can overlap with it.
      for (int p : sets[static_cast<size_t>(previous)]) {
        for (int k : users[static_cast<size_t>(p)]) {
          if (done[static_cast<size_t>(k)]) continue;
          if (overlap[static_cast<size_t>(k)]++ == 0) touched.push_back(k);
        }
      }
      for (int k : touched) {
        if (best < 0 || overlap[static_cast<size_t>(k)] > overlap[static_cast<size_t>(best)] ||
            (overlap[static_cast<size_t>(k)] == overlap[static_cast<size_t>(best)] && k < best)) {
          best = k;
        }
      }
      for (int k : touched) overlap[static_cast<size_t>(k)] = 0;
      touched.clear();
    }
    if (best < 0) {
      while (done[lowest]) ++lowest;
      best = static_cast<int>(lowest);
    }
    done[static_cast<size_t>(best)] = 1;
    order.push_back(best);
    previous = best;
  }
  return order;
}

size_t SearchBytes(size_t pixels, const ReliefOptions& o) {
  const size_t fine = 3 * 4 * static_cast<size_t>(o.search.fine_hypotheses);
  const size_t coarse = 3 * 4 * static_cast<size_t>(o.search.coarse_hypotheses) / 4;
  return pixels * (std::max(fine, coarse) + 4 * static_cast<size_t>(o.neighbours) + 64);
}

size_t KeyPhotoBytes(const StereoInputs& in, int key, size_t vertices, size_t fixed, const ReliefOptions& options) {
  size_t bytes = fixed + WorkBytes(in, {key}, vertices, options), decode = 0;
  for (int p : SetOf(in.neighbours, key)) {
    bytes += in.shells[static_cast<size_t>(p)].PyramidBytes();
    decode = std::max(decode, in.shells[static_cast<size_t>(p)].DecodeBytes());
  }
  return bytes + decode;
}

BatchReport SearchInBatches(const StereoInputs& in, const StereoOutputs& out, const ReliefOptions& options,
                            size_t budget, size_t fixed, ReliefMemory* memory) {
  return Scheduler(in, out, options, budget, fixed, memory).Run();
}

}  // namespace vdtm
