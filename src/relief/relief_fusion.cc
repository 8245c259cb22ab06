#include "relief/relief_fusion.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

namespace vdtm {
namespace {

struct Vote {
  double height;
  double tolerance;
};

// The median of the largest set of votes that agree with one of them within its tolerance; NaN
// when no such set satisfies `options`.
double Consensus(std::vector<Vote>& votes, const FusionOptions& options) {
  if (votes.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::vector<double> best, agree;
  double best_tolerance = 0.0;
  for (const Vote& centre : votes) {
    agree.clear();
    for (const Vote& v : votes) {
      if (std::abs(v.height - centre.height) <= std::max(v.tolerance, centre.tolerance)) agree.push_back(v.height);
    }
    if (agree.size() > best.size()) best = agree, best_tolerance = centre.tolerance;
  }
  if (static_cast<int>(best.size()) < options.min_views || 2 * best.size() < votes.size()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  std::nth_element(best.begin(), best.begin() + best.size() / 2, best.end());
  const double height = best[best.size() / 2];
  // The proxy itself within half the agreement: the photos confirm it, it stays.
  return std::abs(height) <= 0.5 * best_tolerance ? 0.0 : height;
}

// Photo k's answer s for vertex v, if it sees v and answered there; `footprint` lowered to its
// pixel, `seen` set where the proxy depth test passes.
bool AnswerAt(const StereoLevel& level, const ReliefDepthMap& map, const glm::vec3& v, const glm::vec3& n,
              const FusionOptions& options, float* s, double* footprint, uint8_t* seen) {
  const glm::vec3 q = level.camera.CamFromLocal(v);
  const PinholeIntrinsics& k = level.camera.intrinsics;
  if (!(q.z > 0.0f)) return false;
  const float u = static_cast<float>(k.fx * q.x / q.z + k.cx), w = static_cast<float>(k.fy * q.y / q.z + k.cy);
  float proxy_z = 0.0f;
  if (!LookupNearest(level.proxy_depth, u, w, &proxy_z)) return false;
  const double pixel = q.z / std::min(k.fx, k.fy);
  // The vertex lies on the proxy: it is the surface there unless another face is in front.
  if (!(std::abs(proxy_z - q.z) <= 3.0 * pixel + 1e-3 * q.z)) return false;
  *seen = 1;
  const glm::vec3 to_vertex = v - level.camera.center;
  const double along = glm::dot(to_vertex, n);
  if (std::abs(along) < options.min_cos * glm::length(to_vertex)) return false;
  *footprint = std::min(*footprint, pixel);
  return !map.offset.empty() && LookupNearest(map.offset, u, w, s) && !std::isnan(*s);
}

// The vote of an answer s of a photo at `centre` (local frame) whose finest hypotheses are
// `step` apart: the height along n, h = (e^s - 1) n . (v - c), and its agreement tolerance.
Vote VoteOf(float s, const glm::vec3& centre, double step, const glm::vec3& v, const glm::vec3& n,
            const FusionOptions& options) {
  const double along = glm::dot(v - centre, n);
  return Vote{std::expm1(static_cast<double>(s)) * along, options.agreement_steps * step * std::abs(along)};
}

std::vector<std::vector<uint32_t>> Neighbours(const TriangleMesh& mesh) {
  std::vector<std::vector<uint32_t>> ring(mesh.vertices.size());
  for (const auto& f : mesh.faces) {
    for (int e = 0; e < 3; ++e) {
      ring[f[e]].push_back(f[(e + 1) % 3]);
      ring[f[e]].push_back(f[(e + 2) % 3]);
    }
  }
  tbb::parallel_for(size_t{0}, ring.size(), [&](size_t v) {
    std::sort(ring[v].begin(), ring[v].end());
    ring[v].erase(std::unique(ring[v].begin(), ring[v].end()), ring[v].end());
  });
  return ring;
}

// Each free vertex takes the median of its own height and its neighbours'.
void MedianPass(const ReliefGrid& grid, const std::vector<std::vector<uint32_t>>& ring,
                std::vector<double>* height) {
  const std::vector<double> in = *height;
  tbb::parallel_for(size_t{0}, in.size(), [&](size_t v) {
    if (grid.fixed[v] || ring[v].empty()) return;
    std::vector<double> values{in[v]};
    for (uint32_t u : ring[v]) values.push_back(in[u]);
    std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
    (*height)[v] = values[values.size() / 2];
  });
}

// Each vertex without an answer whose neighbours mostly have one takes their mean: a hole in the
// photos' evidence (a glossy pane inside a window's recess, a patch without texture) closes
// from its rim, one ring per pass; what is left after the passes stays on the proxy.
void FillPass(const ReliefGrid& grid, const std::vector<std::vector<uint32_t>>& ring, std::vector<double>* height) {
  const std::vector<double> in = *height;
  tbb::parallel_for(size_t{0}, in.size(), [&](size_t v) {
    if (!std::isnan(in[v]) || grid.fixed[v] || ring[v].empty()) return;
    double sum = 0.0;
    size_t known = 0;
    for (uint32_t u : ring[v]) {
      if (!std::isnan(in[u])) sum += in[u], ++known;
    }
    if (2 * known >= ring[v].size() && known > 0) (*height)[v] = sum / static_cast<double>(known);
  });
}

}  // namespace

FusionEvidence::FusionEvidence(size_t vertices)
    : footprint(vertices, std::numeric_limits<double>::infinity()), seen(vertices, 0) {}

void CastVotes(const ReliefGrid& grid, const std::vector<glm::vec3>& local_vertices, const StereoLevel& level,
               const ReliefDepthMap& map, uint32_t photo, const FusionOptions& options, FusionEvidence* evidence,
               VoteStore* store) {
  const size_t count = local_vertices.size();
  std::vector<float> answer(count, std::numeric_limits<float>::quiet_NaN());
  tbb::parallel_for(size_t{0}, count, [&](size_t i) {
    float s = 0.0f;
    if (AnswerAt(level, map, local_vertices[i], glm::vec3(grid.normal[i]), options, &s, &evidence->footprint[i],
                 &evidence->seen[i])) {
      answer[i] = s;
    }
  });
  std::vector<VertexVote> votes;
  for (size_t i = 0; i < count; ++i) {
    if (!std::isnan(answer[i])) votes.push_back(VertexVote{static_cast<uint32_t>(i), answer[i]});
  }
  store->Add(photo, map.step, std::move(votes));
}

FusedHeights FuseHeights(const ReliefGrid& grid, const std::vector<glm::vec3>& local_vertices,
                         const std::vector<glm::vec3>& centres, const VoteStore& store, FusionEvidence evidence,
                         const FusionOptions& options) {
  const size_t count = local_vertices.size();
  FusedHeights fused;
  fused.height.assign(count, 0.0);
  std::vector<uint8_t> answered(count, 0);
  std::vector<uint32_t> begin;
  std::vector<PhotoVote> chunk_votes;
  for (size_t chunk = 0; chunk < store.Chunks(); ++chunk) {
    store.ReadChunk(chunk, &begin, &chunk_votes);
    const size_t first = chunk * VoteStore::kChunkVertices;
    tbb::parallel_for(size_t{0}, begin.size() - 1, [&](size_t j) {
      const size_t i = first + j;
      const glm::vec3 n(grid.normal[i]);
      std::vector<Vote> votes;
      for (uint32_t e = begin[j]; e < begin[j + 1]; ++e) {
        const PhotoVote& p = chunk_votes[e];
        votes.push_back(VoteOf(p.s, centres[p.photo], store.Step(p.photo), local_vertices[i], n, options));
      }
      answered[i] = votes.empty() ? 0 : 1;
      if (!grid.fixed[i]) fused.height[i] = Consensus(votes, options);
    });
  }
  fused.footprint = std::move(evidence.footprint);
  const std::vector<std::vector<uint32_t>> ring = Neighbours(grid.mesh);
  for (int pass = 0; pass < options.fill_passes; ++pass) FillPass(grid, ring, &fused.height);
  for (double& h : fused.height) {
    if (std::isnan(h)) h = 0.0;
  }
  for (int pass = 0; pass < options.median_passes; ++pass) MedianPass(grid, ring, &fused.height);
  for (size_t i = 0; i < count; ++i) {
    fused.seen += evidence.seen[i];
    fused.answered += answered[i];
  }
  return fused;
}

}  // namespace vdtm
