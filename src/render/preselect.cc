#include "render/preselect.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "render/vertex_weights.h"

namespace vdtm {
namespace {

// About this many sample points over the frame, and at least the smaller number on the surface
// (the grid is refined while the surface covers too little of the frame).
constexpr double kTargetSamples = 1024.0;
constexpr size_t kMinSurfaceSamples = 256;

std::vector<size_t> SurfaceSamples(const GBuffer& g) {
  int stride = std::max(1, static_cast<int>(std::sqrt(g.width * static_cast<double>(g.height) /
                                                      kTargetSamples)));
  std::vector<size_t> samples;
  while (true) {
    samples.clear();
    for (int y = stride / 2; y < g.height; y += stride) {
      for (int x = stride / 2; x < g.width; x += stride) {
        const size_t i = g.Index(x, y);
        if (g.Covered(i)) samples.push_back(i);
      }
    }
    if (samples.size() >= kMinSurfaceSamples || stride == 1) return samples;
    stride = std::max(1, stride / 2);
  }
}

}  // namespace

std::vector<size_t> PreselectCandidates(const std::vector<Candidate>& candidates,
                                        const GBuffer& g, const glm::vec3& virtual_center,
                                        const RenderOptions& options, int cap) {
  std::vector<size_t> keep = RankCandidates(candidates, g, virtual_center, options, cap);
  std::sort(keep.begin(), keep.end());
  return keep;
}

std::vector<size_t> RankCandidates(const std::vector<Candidate>& candidates, const GBuffer& g,
                                   const glm::vec3& virtual_center, const RenderOptions& options,
                                   int cap) {
  const size_t n = candidates.size();
  std::vector<size_t> keep(n);
  std::iota(keep.begin(), keep.end(), size_t{0});
  if (cap <= 0 || static_cast<size_t>(cap) >= n) return keep;

  // Visibility at the coarsest depth level, resident for every photo whatever the budget: the
  // ranking reads every candidate, the frame later only the kept ones (source_store.h).
  std::vector<Candidate> coarse;
  coarse.reserve(n);
  for (const Candidate& c : candidates) coarse.push_back(WithCoarsestDepth(c, options));
  const std::vector<size_t> samples = SurfaceSamples(g);
  const int slots = options.k + 1;
  std::vector<WeightEntry> chosen(samples.size() * slots);
  std::vector<uint8_t> in_frame(samples.size() * n, 0);
  tbb::parallel_for(size_t{0}, samples.size(), [&](size_t s) {
    std::vector<std::pair<float, int32_t>> scratch;
    scratch.reserve(n);
    const size_t i = samples[s];
    const glm::vec3 p = g.position[i], normal = g.normal[i];
    EvaluateSelection(coarse, p, normal, g.face_id[i], virtual_center, options, true, p,
                      &scratch, &chosen[s * slots]);
    const float n_dot_v = glm::dot(normal, p - virtual_center);
    for (size_t j = 0; j < n; ++j) {
      const Candidate& c = candidates[j];
      const float hz = glm::dot(glm::vec3(c.rows[2]), p) + c.rows[2].w;
      const float hx = glm::dot(glm::vec3(c.rows[0]), p) + c.rows[0].w;
      const float hy = glm::dot(glm::vec3(c.rows[1]), p) + c.rows[1].w;
      in_frame[s * n + j] = hz > 0.0f && hx >= 0.0f && hy >= 0.0f && hx <= c.width * hz &&
                            hy <= c.height * hz &&
                            glm::dot(normal, p - c.center) * n_dot_v > 0.0f;
    }
  });

  struct Score {
    int votes = 0;
    double weight = 0.0;
    int overlap = 0;
  };
  std::vector<Score> score(n);
  for (size_t s = 0; s < samples.size(); ++s) {
    for (int e = 0; e < slots; ++e) {
      const WeightEntry& entry = chosen[s * slots + e];
      if (entry.candidate < 0) continue;
      ++score[entry.candidate].votes;
      score[entry.candidate].weight += entry.weight;
    }
    for (size_t j = 0; j < n; ++j) score[j].overlap += in_frame[s * n + j];
  }
  std::sort(keep.begin(), keep.end(), [&](size_t a, size_t b) {
    const Score& sa = score[a];
    const Score& sb = score[b];
    if (sa.votes != sb.votes) return sa.votes > sb.votes;
    if (sa.weight != sb.weight) return sa.weight > sb.weight;
    if (sa.overlap != sb.overlap) return sa.overlap > sb.overlap;
    return a < b;
  });
  keep.resize(cap);
  return keep;
}

std::vector<int> FinestLevels(const std::vector<Candidate>& candidates, const GBuffer& g,
                              const glm::vec3& virtual_center, float virtual_focal,
                              const RenderOptions& options) {
  const size_t n = candidates.size();
  std::vector<int> levels(n, 0);
  if (n == 0) return levels;
  std::vector<Candidate> coarse;
  coarse.reserve(n);
  for (const Candidate& c : candidates) coarse.push_back(WithCoarsestDepth(c, options));
  const std::vector<size_t> samples = SurfaceSamples(g);
  const int slots = options.k + 1;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> smallest(n, kInf);
  std::mutex mutex;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, samples.size(), 64),
                    [&](const tbb::blocked_range<size_t>& range) {
    std::vector<float> local(n, kInf);
    std::vector<std::pair<float, int32_t>> scratch;
    std::vector<WeightEntry> chosen(slots);
    for (size_t s = range.begin(); s != range.end(); ++s) {
      const size_t i = samples[s];
      const glm::vec3 p = g.position[i], normal = g.normal[i];
      const glm::vec3 virtual_ray = glm::normalize(p - virtual_center);
      const float cos_v = std::max(std::abs(glm::dot(normal, virtual_ray)), 1e-3f);
      const float pixel_footprint = g.depth[i] / virtual_focal;
      EvaluateSelection(coarse, p, normal, g.face_id[i], virtual_center, options, true, p,
                        &scratch, chosen.data());
      for (int e = 0; e < slots; ++e) {
        if (chosen[e].candidate < 0 || !(chosen[e].weight > 0.0f)) continue;
        const size_t j = static_cast<size_t>(chosen[e].candidate);
        const Candidate& c = candidates[j];
        const float hz = glm::dot(glm::vec3(c.rows[2]), p) + c.rows[2].w;
        const glm::vec3 d = p - c.center;
        const float cos_r = std::abs(glm::dot(normal, d)) / glm::length(d);
        local[j] = std::min(local[j], SourceFootprint(pixel_footprint, c.focal, hz, cos_r, cos_v));
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    for (size_t j = 0; j < n; ++j) smallest[j] = std::min(smallest[j], local[j]);
  });
  constexpr float kSqrt2 = 1.41421356f;
  int finest_seen = std::numeric_limits<int>::max();
  for (size_t j = 0; j < n; ++j) {
    const int last = candidates[j].view->color_levels() - 1;
    if (smallest[j] == kInf) {
      levels[j] = -1;
      continue;
    }
    // SampleFiltered reads levels floor(log2(footprint) - 0.5) and the next. A pixel between
    // samples with a smaller footprint samples this level instead (a little blurrier there): a
    // margin of 1.5 kept 2.84 GB resident for a 1280x720 frame of 24 MP photos, none 1.87 GB,
    // at the same held-out PSNR on sample_project (23.83 dB).
    int level = 0;
    const float footprint = smallest[j];
    if (footprint > kSqrt2) level = static_cast<int>(std::floor(std::log2(footprint) - 0.5f));
    levels[j] = std::clamp(level, 0, std::max(0, last));
    finest_seen = std::min(finest_seen, levels[j]);
  }
  for (size_t j = 0; j < n; ++j) {
    if (levels[j] >= 0) continue;
    const int last = candidates[j].view->color_levels() - 1;
    if (finest_seen != std::numeric_limits<int>::max()) {
      levels[j] = std::min(finest_seen, last);
    } else {
      // No sample blends any photo (the frame shows no proxy): the level the environment
      // (environment.h) samples, a direction's footprint: the photo's focal over the view's.
      const float footprint = candidates[j].focal / virtual_focal;
      const int level = footprint > 1.41421356f ? static_cast<int>(std::floor(std::log2(footprint) - 0.5f)) : 0;
      levels[j] = std::clamp(level, 0, std::max(0, last));
    }
  }
  return levels;
}

}  // namespace vdtm
