#include "synth/bvh.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace vdtm {

namespace {

constexpr uint32_t kLeafSize = 4;

glm::vec3 SafeInverse(const glm::vec3& d) {
  const float inf = std::numeric_limits<float>::infinity();
  return {d.x != 0.0f ? 1.0f / d.x : inf, d.y != 0.0f ? 1.0f / d.y : inf,
          d.z != 0.0f ? 1.0f / d.z : inf};
}

}  // namespace

std::optional<float> IntersectRayTriangle(const SynthRay& ray, const glm::vec3& v0,
                                          const glm::vec3& v1, const glm::vec3& v2, float t_min,
                                          float t_max) {
  const glm::vec3 e1 = v1 - v0;
  const glm::vec3 e2 = v2 - v0;
  const glm::vec3 p = glm::cross(ray.direction, e2);
  const float det = glm::dot(e1, p);
  if (det == 0.0f) return std::nullopt;  // ray parallel to the triangle's plane
  const float inv_det = 1.0f / det;
  const glm::vec3 s = ray.origin - v0;
  const float u = glm::dot(s, p) * inv_det;
  if (u < 0.0f || u > 1.0f) return std::nullopt;
  const glm::vec3 q = glm::cross(s, e1);
  const float v = glm::dot(ray.direction, q) * inv_det;
  if (v < 0.0f || u + v > 1.0f) return std::nullopt;
  const float t = glm::dot(e2, q) * inv_det;
  if (t <= t_min || t >= t_max) return std::nullopt;
  return t;
}

SynthBvh::SynthBvh(const TriangleMesh& mesh, const std::vector<uint32_t>& faces) {
  face_ids_ = faces;
  if (face_ids_.empty()) {
    face_ids_.resize(mesh.faces.size());
    for (size_t i = 0; i < face_ids_.size(); ++i) face_ids_[i] = static_cast<uint32_t>(i);
  }
  const size_t n = face_ids_.size();
  VDTM_CHECK_MSG(n > 0 && n < std::numeric_limits<uint32_t>::max(), "BVH needs triangles");
  v0_.resize(n);
  v1_.resize(n);
  v2_.resize(n);
  std::vector<glm::vec3> centroids(n);
  order_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    VDTM_CHECK(face_ids_[i] < mesh.faces.size());
    const auto& f = mesh.faces[face_ids_[i]];
    v0_[i] = glm::vec3(mesh.vertices[f[0]]);
    v1_[i] = glm::vec3(mesh.vertices[f[1]]);
    v2_[i] = glm::vec3(mesh.vertices[f[2]]);
    centroids[i] = (v0_[i] + v1_[i] + v2_[i]) / 3.0f;
    order_[i] = static_cast<uint32_t>(i);
  }
  nodes_.reserve(2 * n + 1);
  Build(0, static_cast<uint32_t>(n), centroids);
}

namespace {

float HalfArea(const glm::vec3& lo, const glm::vec3& hi) {
  const glm::vec3 e = glm::max(hi - lo, glm::vec3(0.0f));
  return e.x * e.y + e.y * e.z + e.z * e.x;
}

constexpr int kBins = 16;
constexpr float kBig = std::numeric_limits<float>::max();

// The corners of the local triangles, for their bounds.
struct TriangleCorners {
  const std::vector<glm::vec3>& v0;
  const std::vector<glm::vec3>& v1;
  const std::vector<glm::vec3>& v2;

  glm::vec3 Min(uint32_t tri) const { return glm::min(v0[tri], glm::min(v1[tri], v2[tri])); }
  glm::vec3 Max(uint32_t tri) const { return glm::max(v0[tri], glm::max(v1[tri], v2[tri])); }
};

// The bounds of a node's triangles (lo, hi) and of their centroids (clo, chi).
struct NodeBounds {
  glm::vec3 lo{kBig}, hi{-kBig}, clo{kBig}, chi{-kBig};
};

NodeBounds BoundsOf(const std::vector<uint32_t>& order, uint32_t begin, uint32_t end,
                    const TriangleCorners& corners, const std::vector<glm::vec3>& centroids) {
  NodeBounds bounds;
  for (uint32_t i = begin; i < end; ++i) {
    const uint32_t tri = order[i];
    bounds.lo = glm::min(bounds.lo, corners.Min(tri));
    bounds.hi = glm::max(bounds.hi, corners.Max(tri));
    bounds.clo = glm::min(bounds.clo, centroids[tri]);
    bounds.chi = glm::max(bounds.chi, centroids[tri]);
  }
  return bounds;
}

// The bin of a centroid along `axis`, of kBins over the centroids' extent.
int BinOf(const glm::vec3& centroid, int axis, const NodeBounds& bounds, float extent) {
  return std::min(kBins - 1,
                  static_cast<int>(kBins * (centroid[axis] - bounds.clo[axis]) / extent));
}

struct Bins {
  glm::vec3 lo[kBins], hi[kBins];
  uint32_t count[kBins] = {};
};

Bins BinAlong(int axis, const std::vector<uint32_t>& order, uint32_t begin, uint32_t end,
              const TriangleCorners& corners, const std::vector<glm::vec3>& centroids,
              const NodeBounds& bounds, float extent) {
  Bins bins;
  for (int b = 0; b < kBins; ++b) {
    bins.lo[b] = glm::vec3(kBig);
    bins.hi[b] = glm::vec3(-kBig);
  }
  for (uint32_t i = begin; i < end; ++i) {
    const uint32_t tri = order[i];
    const int b = BinOf(centroids[tri], axis, bounds, extent);
    ++bins.count[b];
    bins.lo[b] = glm::min(bins.lo[b], corners.Min(tri));
    bins.hi[b] = glm::max(bins.hi[b], corners.Max(tri));
  }
  return bins;
}

// The cheapest split so far: triangles in bins below `split` along `axis` go left.
struct SahSplit {
  float cost;
  int axis = -1;
  int split = 0;
};

// Every split between the bins along `axis`, priced; the cheaper ones replace *best.
void SweepBins(const Bins& bins, int axis, const NodeBounds& bounds, SahSplit* best) {
  // Sweep: right-side areas from the top, then left sides from the bottom.
  float right_area[kBins];
  uint32_t right_count[kBins];
  glm::vec3 rlo(kBig), rhi(-kBig);
  uint32_t rc = 0;
  for (int b = kBins - 1; b > 0; --b) {
    rlo = glm::min(rlo, bins.lo[b]);
    rhi = glm::max(rhi, bins.hi[b]);
    rc += bins.count[b];
    right_area[b] = rc > 0 ? HalfArea(rlo, rhi) : 0.0f;
    right_count[b] = rc;
  }
  glm::vec3 llo(kBig), lhi(-kBig);
  uint32_t lc = 0;
  for (int b = 1; b < kBins; ++b) {
    llo = glm::min(llo, bins.lo[b - 1]);
    lhi = glm::max(lhi, bins.hi[b - 1]);
    lc += bins.count[b - 1];
    if (lc == 0 || right_count[b] == 0) continue;
    // The constant traversal cost (one box test ~ one triangle) favours fewer levels.
    const float cost = 1.0f * HalfArea(bounds.lo, bounds.hi) +
                       static_cast<float>(lc) * HalfArea(llo, lhi) +
                       static_cast<float>(right_count[b]) * right_area[b];
    if (cost < best->cost) {
      best->cost = cost;
      best->axis = axis;
      best->split = b;
    }
  }
}

}  // namespace

// Binned surface area heuristic (Wald 2007, "On fast construction of SAH-based bounding volume
// hierarchies"): the scene mixes long walls and tiny sills, where a median split wastes much.
// Deterministic: bins depend only on the geometry, ties go to the lower axis and bin.
uint32_t SynthBvh::Build(uint32_t begin, uint32_t end, const std::vector<glm::vec3>& centroids) {
  const uint32_t index = static_cast<uint32_t>(nodes_.size());
  nodes_.emplace_back();
  const TriangleCorners corners{v0_, v1_, v2_};
  const NodeBounds bounds = BoundsOf(order_, begin, end, corners, centroids);
  nodes_[index].box_min = bounds.lo;
  nodes_[index].box_max = bounds.hi;
  const uint32_t count = end - begin;
  const auto make_leaf = [&]() {
    nodes_[index].offset = begin;
    nodes_[index].count = count;
    return index;
  };
  if (count <= kLeafSize) return make_leaf();

  SahSplit best{static_cast<float>(count) * HalfArea(bounds.lo, bounds.hi)};  // cost of a leaf
  for (int axis = 0; axis < 3; ++axis) {
    const float extent = bounds.chi[axis] - bounds.clo[axis];
    if (extent <= 0.0f) continue;
    SweepBins(BinAlong(axis, order_, begin, end, corners, centroids, bounds, extent), axis, bounds,
              &best);
  }
  if (best.axis < 0) {
    if (count <= 4 * kLeafSize) return make_leaf();
    // No split beats a leaf (coincident centroids): fall back to halving the list.
    best.axis = 0;
  }
  uint32_t mid;
  if (best.axis >= 0 && best.split > 0) {
    const int axis = best.axis;
    const float extent = bounds.chi[axis] - bounds.clo[axis];
    const auto in_left = [&](uint32_t tri) {
      return BinOf(centroids[tri], axis, bounds, extent) < best.split;
    };
    mid = static_cast<uint32_t>(
        std::stable_partition(order_.begin() + begin, order_.begin() + end, in_left) -
        order_.begin());
  } else {
    mid = begin + count / 2;
  }
  Build(begin, mid, centroids);
  const uint32_t second = Build(mid, end, centroids);
  nodes_[index].offset = second;
  nodes_[index].count = 0;
  return index;
}

template <bool kAnyHit>
std::optional<SynthHit> SynthBvh::Traverse(const SynthRay& ray, float t_min, float t_max) const {
  const glm::vec3 inv = SafeInverse(ray.direction);
  std::optional<SynthHit> best;
  uint32_t stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    float t_enter = 0.0f;
    if (!IntersectRayBox(ray.origin, inv, node.box_min, node.box_max, t_min, t_max, &t_enter)) {
      continue;
    }
    if (node.count > 0) {
      for (uint32_t i = node.offset; i < node.offset + node.count; ++i) {
        const uint32_t tri = order_[i];
        const auto t = IntersectRayTriangle(ray, v0_[tri], v1_[tri], v2_[tri], t_min, t_max);
        if (!t) continue;
        if constexpr (kAnyHit) return SynthHit{*t, face_ids_[tri]};
        // Equal t (shared edges): the lower triangle id wins, so the result does not depend on
        // the traversal order.
        if (!best || *t < best->t || (*t == best->t && face_ids_[tri] < best->face)) {
          best = SynthHit{*t, face_ids_[tri]};
          t_max = std::nextafter(*t, std::numeric_limits<float>::max());
        }
      }
      continue;
    }
    const uint32_t first = static_cast<uint32_t>(&node - nodes_.data()) + 1;
    const uint32_t second = node.offset;
    // Visit the child nearer along the ray first (pushed last) so t_max shrinks sooner.
    const glm::vec3 c1 = nodes_[first].box_min + nodes_[first].box_max;
    const glm::vec3 c2 = nodes_[second].box_min + nodes_[second].box_max;
    const bool first_nearer = glm::dot(c1 - c2, ray.direction) <= 0.0f;
    VDTM_CHECK(top + 2 <= 64);
    if (first_nearer) {
      stack[top++] = second;
      stack[top++] = first;
    } else {
      stack[top++] = first;
      stack[top++] = second;
    }
  }
  return best;
}

std::optional<SynthHit> SynthBvh::Intersect(const SynthRay& ray, float t_min, float t_max) const {
  return Traverse<false>(ray, t_min, t_max);
}

bool SynthBvh::Occluded(const SynthRay& ray, float t_min, float t_max) const {
  return Traverse<true>(ray, t_min, t_max).has_value();
}

}  // namespace vdtm
