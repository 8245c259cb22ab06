#include "render/vertex_weights.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "render/fitness.h"
#include "render/source_view.h"

namespace vdtm {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Lattice point (a, b), a + b <= n, of a face subdivided n times per edge: barycentric
// (1 - (a + b)/n, a/n, b/n). Rows of constant b, each one shorter than the last.
int LatticeIndex(int a, int b, int n) { return b * (n + 1) - b * (b - 1) / 2 + a; }

// Does the photo see the face near evaluation point p (pixel (u, v), depth z)? VisibleIn at p,
// or the face's id in one of the 3 x 3 depth texels around it, or VisibleIn at a point moved
// from p towards `inside` (the face's centroid) by about 2 depth texels, a quarter, half or all
// of the way: an evaluation point may be a corner, which lies on the face's silhouette in the
// photo, and a face seen at a grazing angle may cover no texel centre near it.
bool VisibleNear(const Candidate& c, const glm::vec3& p, float u, float v, float z, int32_t face,
                 float tan_incidence, const glm::vec3& inside) {
  if (VisibleIn(c, p, u, v, z, face, tan_incidence)) return true;
  const int x = std::min(c.depth_w - 1, std::max(0, static_cast<int>(u * c.depth_sx)));
  const int y = std::min(c.depth_h - 1, std::max(0, static_cast<int>(v * c.depth_sy)));
  for (int yy = std::max(0, y - 1); yy <= std::min(c.depth_h - 1, y + 1); ++yy) {
    for (int xx = std::max(0, x - 1); xx <= std::min(c.depth_w - 1, x + 1); ++xx) {
      if (DepthFaceAt(c, static_cast<size_t>(yy) * c.depth_w + xx) == face) return true;
    }
  }
  const float hz = glm::dot(glm::vec3(c.rows[2]), inside) + c.rows[2].w;
  if (!(hz > 0.0f)) return false;
  const float du = ((glm::dot(glm::vec3(c.rows[0]), inside) + c.rows[0].w) / hz - u) * c.depth_sx;
  const float dv = ((glm::dot(glm::vec3(c.rows[1]), inside) + c.rows[1].w) / hz - v) * c.depth_sy;
  const float texels = std::sqrt(du * du + dv * dv);
  if (!(texels > 0.0f)) return false;
  for (const float t : {std::min(0.25f, 2.0f / texels), 0.25f, 0.5f, 1.0f}) {
    const glm::vec3 q = p + t * (inside - p);
    const float qz = glm::dot(glm::vec3(c.rows[2]), q) + c.rows[2].w;
    if (!(qz > 0.0f)) continue;
    const float qu = (glm::dot(glm::vec3(c.rows[0]), q) + c.rows[0].w) / qz;
    const float qv = (glm::dot(glm::vec3(c.rows[1]), q) + c.rows[1].w) / qz;
    if (!(qu >= 0.0f && qv >= 0.0f && qu <= c.width && qv <= c.height)) continue;
    if (VisibleIn(c, q, qu, qv, qz, face, tan_incidence)) return true;
  }
  return false;
}

// The sub-triangle of the lattice of `face` (subdivided `n` times per edge) that holds p: its
// corners (pa[c], pb[c]) and p's barycentric coordinates `lambda` in it. False for a
// degenerate face.
bool LatticeTriangle(const LocalMesh& mesh, int32_t face, const glm::vec3& p, int n, int pa[3],
                     int pb[3], float lambda[3]) {
  // Barycentric coordinates of p in the face, then the sub-triangle of the lattice holding it.
  const auto& tri = mesh.faces[face];
  const glm::vec3 v0 = mesh.vertices[tri[0]];
  const glm::vec3 e1 = mesh.vertices[tri[1]] - v0, e2 = mesh.vertices[tri[2]] - v0,
                  q = p - v0;
  const float d00 = glm::dot(e1, e1), d01 = glm::dot(e1, e2), d11 = glm::dot(e2, e2);
  const float d20 = glm::dot(q, e1), d21 = glm::dot(q, e2);
  const float denom = d00 * d11 - d01 * d01;
  if (!(denom > 0.0f)) return false;
  float beta = std::clamp((d11 * d20 - d01 * d21) / denom, 0.0f, 1.0f);
  float gamma = std::clamp((d00 * d21 - d01 * d20) / denom, 0.0f, 1.0f);
  if (beta + gamma > 1.0f) {
    const float s = 1.0f / (beta + gamma);
    beta *= s;
    gamma *= s;
  }
  const float sa = beta * n, sb = gamma * n;
  int a0 = std::min(n - 1, static_cast<int>(sa));
  int b0 = std::min(n - 1, static_cast<int>(sb));
  if (a0 + b0 > n - 1) {  // on the far edge, rounding: step back into the last row
    if (a0 > 0) --a0; else --b0;
  }
  const float ra = sa - a0, rb = sb - b0;
  if (ra + rb <= 1.0f || a0 + b0 == n - 1) {  // the last row has no upper triangles
    pa[0] = a0; pb[0] = b0; lambda[0] = std::max(0.0f, 1.0f - ra - rb);
    pa[1] = a0 + 1; pb[1] = b0; lambda[1] = ra;
    pa[2] = a0; pb[2] = b0 + 1; lambda[2] = rb;
  } else {
    pa[0] = a0 + 1; pb[0] = b0 + 1; lambda[0] = ra + rb - 1.0f;
    pa[1] = a0; pb[1] = b0 + 1; lambda[1] = 1.0f - ra;
    pa[2] = a0 + 1; pb[2] = b0; lambda[2] = 1.0f - rb;
  }
  return true;
}

// Of the m > k photos in `ids` and `weights`, keeps those of the k largest weights in the first
// k entries, each less the (k+1)-th's; returns k.
int KeepLargest(int k, int m, int32_t* ids, float* weights) {
  // At most k photos per pixel, as in the exact mode: the k largest interpolated weights less
  // the (k+1)-th, so that a photo enters or leaves the k with weight 0 (continuous, as ULR's
  // threshold). Ties go to the lower candidate index: deterministic.
  int order[3 * 64];
  for (int e = 0; e < m; ++e) order[e] = e;
  std::partial_sort(order, order + k + 1, order + m, [&](int a, int b) {
    return weights[a] > weights[b] || (weights[a] == weights[b] && ids[a] < ids[b]);
  });
  const float thresh = weights[order[k]];
  int32_t kept_ids[64];
  float kept_weights[64];
  for (int r = 0; r < k; ++r) {
    kept_ids[r] = ids[order[r]];
    kept_weights[r] = weights[order[r]] - thresh;
  }
  m = k;
  for (int r = 0; r < m; ++r) {
    ids[r] = kept_ids[r];
    weights[r] = kept_weights[r];
  }
  return m;
}

}  // namespace

void EvaluateSelection(const std::vector<Candidate>& candidates, const glm::vec3& p,
                       const glm::vec3& normal, int32_t face, const glm::vec3& virtual_center,
                       const RenderOptions& options, bool at_pixel, const glm::vec3& inside,
                       std::vector<std::pair<float, int32_t>>* scratch, WeightEntry* out) {
  const int k = options.k;
  for (int e = 0; e <= k; ++e) out[e] = {-1, 0.0f};
  const glm::vec3 virtual_ray = glm::normalize(p - virtual_center);
  const float n_dot_v = glm::dot(normal, virtual_ray);
  std::vector<std::pair<float, int32_t>>& scored = *scratch;
  scored.clear();
  for (size_t j = 0; j < candidates.size(); ++j) {
    const Candidate& c = candidates[j];
    const glm::vec3 d = p - c.center;
    const float n_dot_d = glm::dot(normal, d);
    if (!(n_dot_d * n_dot_v > 0.0f)) continue;  // the other side of the face
    const float hz = glm::dot(glm::vec3(c.rows[2]), p) + c.rows[2].w;
    const float u = (glm::dot(glm::vec3(c.rows[0]), p) + c.rows[0].w) / hz;
    const float v = (glm::dot(glm::vec3(c.rows[1]), p) + c.rows[1].w) / hz;
    const bool in_frame = hz > 0.0f && u >= 0.0f && v >= 0.0f && u <= c.width && v <= c.height;
    if (at_pixel && !in_frame) continue;
    if (in_frame) {
      const float tan_incidence = TanIncidence(n_dot_d, glm::dot(d, d));
      if (!(at_pixel ? VisibleIn(c, p, u, v, hz, face, tan_incidence)
                     : VisibleNear(c, p, u, v, hz, face, tan_incidence, inside))) {
        continue;
      }
    }
    scored.push_back({FitnessPenalty(options.fitness, d, virtual_ray, normal),
                      static_cast<int32_t>(j)});
  }
  // (penalty, candidate) pairs order ties by candidate: deterministic.
  const size_t wanted = std::min(scored.size(), static_cast<size_t>(k + 1));
  std::partial_sort(scored.begin(), scored.begin() + wanted, scored.end());
  const float thresh =
      wanted == static_cast<size_t>(k + 1) ? UlrThreshold(scored[0].first, scored[k].first) : kInf;
  if (wanted == static_cast<size_t>(k + 1)) out[k] = {scored[k].second, 0.0f};
  const int blend_count = static_cast<int>(std::min(wanted, static_cast<size_t>(k)));
  float total = 0.0f;
  for (int e = 0; e < blend_count; ++e) {
    const float w = UlrWeight(scored[e].first, thresh, options.epsilon);
    out[e] = {scored[e].second, w};
    total += w;
  }
  if (!(total > 0.0f)) {
    for (int e = 0; e < k; ++e) out[e] = {-1, 0.0f};
    return;
  }
  for (int e = 0; e < blend_count; ++e) out[e].weight /= total;
}

InterpolatedWeights InterpolatedWeights::Build(const std::vector<Candidate>& candidates,
                                               const LocalMesh& mesh, const GBuffer& g,
                                               const glm::vec3& virtual_center,
                                               const RenderOptions& options) {
  VDTM_CHECK(options.weights != WeightMode::kPixel);
  InterpolatedWeights table;
  table.mode_ = options.weights;
  table.k_ = options.k;
  table.n_ = options.weights == WeightMode::kSubdivided ? options.subdivide : 1;
  table.points_per_face_ =
      options.weights == WeightMode::kFace ? 1 : (table.n_ + 1) * (table.n_ + 2) / 2;

  // The faces this frame sees (a set: the result does not depend on the schedule).
  const size_t faces = mesh.faces.size();
  const std::unique_ptr<std::atomic<uint8_t>[]> seen(new std::atomic<uint8_t>[faces]);
  for (size_t f = 0; f < faces; ++f) seen[f].store(0, std::memory_order_relaxed);
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      const int32_t f = g.face_id[g.Index(x, y)];
      if (f != kNoFace) seen[f].store(1, std::memory_order_relaxed);
    }
  });
  table.slot_.assign(faces, -1);
  std::vector<int32_t> visible;
  for (size_t f = 0; f < faces; ++f) {
    if (seen[f].load(std::memory_order_relaxed) != 0) {
      table.slot_[f] = static_cast<int32_t>(visible.size());
      visible.push_back(static_cast<int32_t>(f));
    }
  }

  const int points = table.points_per_face_, n = table.n_, stride = table.k_ + 1;
  table.entries_.assign(visible.size() * points * stride, {-1, 0.0f});
  tbb::parallel_for(size_t{0}, visible.size(), [&](size_t s) {
    std::vector<std::pair<float, int32_t>> scratch;
    scratch.reserve(candidates.size());
    const int32_t f = visible[s];
    const auto& face = mesh.faces[f];
    const glm::vec3 v0 = mesh.vertices[face[0]], v1 = mesh.vertices[face[1]],
                    v2 = mesh.vertices[face[2]];
    const glm::vec3 centroid = (v0 + v1 + v2) / 3.0f;
    WeightEntry* row = &table.entries_[s * points * stride];
    if (table.mode_ == WeightMode::kFace) {
      EvaluateSelection(candidates, centroid, mesh.face_normals[f], f, virtual_center, options,
                        false, centroid, &scratch, row);
      return;
    }
    for (int b = 0; b <= n; ++b) {
      for (int a = 0; a + b <= n; ++a) {
        const float fa = static_cast<float>(a) / n, fb = static_cast<float>(b) / n;
        const glm::vec3 p = v0 + fa * (v1 - v0) + fb * (v2 - v0);
        EvaluateSelection(candidates, p, mesh.face_normals[f], f, virtual_center, options, false,
                          centroid, &scratch, &row[LatticeIndex(a, b, n) * stride]);
      }
    }
  });
  return table;
}

const WeightEntry* InterpolatedWeights::At(int32_t face, int point) const {
  if (face < 0 || static_cast<size_t>(face) >= slot_.size() || slot_[face] < 0) return nullptr;
  return &entries_[(static_cast<size_t>(slot_[face]) * points_per_face_ + point) * (k_ + 1)];
}

bool InterpolatedWeights::Blend(const std::vector<Candidate>& candidates, const LocalMesh& mesh,
                                int32_t face, const glm::vec3& p, const glm::vec3& normal,
                                float cos_v, float pixel_footprint, const float* lut,
                                PixelBlend* out) const {
  const WeightEntry* corner[3] = {nullptr, nullptr, nullptr};
  float lambda[3] = {1.0f, 0.0f, 0.0f};
  if (mode_ == WeightMode::kFace) {
    corner[0] = At(face, 0);
    if (corner[0] == nullptr) return false;
  } else {
    int pa[3], pb[3];
    if (!LatticeTriangle(mesh, face, p, n_, pa, pb, lambda)) return false;
    for (int c = 0; c < 3; ++c) {
      corner[c] = At(face, LatticeIndex(pa[c], pb[c], n_));
      if (corner[c] == nullptr) return false;
    }
  }

  // The union of the corners' photos with interpolated weights (at most 3k, a short list).
  int32_t ids[3 * 64];
  float weights[3 * 64];
  int m = 0;
  for (int c = 0; c < 3; ++c) {
    if (corner[c] == nullptr || !(lambda[c] > 0.0f)) continue;
    for (int e = 0; e < k_ && corner[c][e].candidate >= 0; ++e) {
      const int32_t j = corner[c][e].candidate;
      const float w = lambda[c] * corner[c][e].weight;
      int at = 0;
      while (at < m && ids[at] != j) ++at;
      if (at == m) {
        ids[m] = j;
        weights[m++] = w;
      } else {
        weights[at] += w;
      }
    }
  }
  if (m > k_) m = KeepLargest(k_, m, ids, weights);

  PixelBlend blend;
  const float cos_ratio_bound = CosRatioBound(cos_v);
  for (int e = 0; e < m; ++e) {
    if (!(weights[e] > 0.0f)) continue;
    const Candidate& c = candidates[ids[e]];
    const float hz = glm::dot(glm::vec3(c.rows[2]), p) + c.rows[2].w;
    if (!(hz > 0.0f)) continue;
    const float u = (glm::dot(glm::vec3(c.rows[0]), p) + c.rows[0].w) / hz;
    const float v = (glm::dot(glm::vec3(c.rows[1]), p) + c.rows[1].w) / hz;
    if (!(u >= 0.0f && v >= 0.0f && u <= c.width && v <= c.height)) continue;
    const glm::vec3 d = p - c.center;
    const float n_dot_d = glm::dot(normal, d), d2 = glm::dot(d, d);
    if (!VisibleAlong(c, p, u, v, hz, face, n_dot_d, d2)) continue;
    // A photo fading out of the frame's preselection (Candidate::presence) fades its weight;
    // it keeps its place in the evaluation points' selection until it is left out.
    glm::vec4 texel = SampleForFootprint(c, u, v, hz, n_dot_d, d2, pixel_footprint, cos_v,
                                         cos_ratio_bound, lut);
    if (c.presence != 1.0f) texel *= c.presence;
    if (!(texel.w > 0.0f)) continue;
    const float weight = weights[e] * texel.w;
    if (!(weight > 0.0f)) continue;
    blend.Add(texel, weight, c.source, c.correction);
  }
  if (!(blend.total > 0.0f)) return false;
  *out = blend;
  return true;
}

}  // namespace vdtm
