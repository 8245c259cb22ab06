// A bounding volume hierarchy over the triangles of the synthetic scene, for the ground-truth
// ray tracer. Single precision: the scene is built around the origin at metre scale, so float
// keeps ~1e-6 m resolution, far below a pixel's footprint.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <glm/glm.hpp>

#include "geometry/mesh.h"

namespace vdtm {

// A ray o + t d; d need not be unit length, t is measured in units of |d|.
struct SynthRay {
  glm::vec3 origin{0.0f};
  glm::vec3 direction{0.0f, 0.0f, 1.0f};
};

// Slab test (Kay & Kajiya 1986, "Ray tracing complex scenes"): whether the ray meets the box
// within [t_min, t_max]; *t_enter gets the entry parameter (clamped to t_min). `inv_direction` is
// 1/d per component (infinite for zero components).
inline bool IntersectRayBox(const glm::vec3& origin, const glm::vec3& inv_direction,
                            const glm::vec3& box_min, const glm::vec3& box_max, float t_min,
                            float t_max, float* t_enter) {
  for (int axis = 0; axis < 3; ++axis) {
    float t0 = (box_min[axis] - origin[axis]) * inv_direction[axis];
    float t1 = (box_max[axis] - origin[axis]) * inv_direction[axis];
    // A zero direction component with the origin on a slab plane gives 0 * inf = NaN; such a ray
    // runs inside the plane, which counts as inside the slab.
    if (t0 != t0) t0 = -std::numeric_limits<float>::infinity();
    if (t1 != t1) t1 = std::numeric_limits<float>::infinity();
    const float near = t0 < t1 ? t0 : t1;
    const float far = t0 < t1 ? t1 : t0;
    t_min = near > t_min ? near : t_min;
    t_max = far < t_max ? far : t_max;
    if (t_min > t_max) return false;
  }
  if (t_enter != nullptr) *t_enter = t_min;
  return true;
}

// Möller & Trumbore 1997, "Fast, minimum storage ray-triangle intersection"; two-sided.
// Returns t when it lies in (t_min, t_max).
std::optional<float> IntersectRayTriangle(const SynthRay& ray, const glm::vec3& v0,
                                          const glm::vec3& v1, const glm::vec3& v2, float t_min,
                                          float t_max);

struct SynthHit {
  float t = 0.0f;
  uint32_t face = 0;  // index into the mesh's faces
};

class SynthBvh {
 public:
  // Over the listed faces of the mesh (all when `faces` is empty); hits report mesh face ids.
  explicit SynthBvh(const TriangleMesh& mesh, const std::vector<uint32_t>& faces = {});

  // Nearest hit with t in (t_min, t_max).
  std::optional<SynthHit> Intersect(const SynthRay& ray, float t_min, float t_max) const;
  // Whether anything is hit in (t_min, t_max): cheaper than Intersect (shadow rays).
  bool Occluded(const SynthRay& ray, float t_min, float t_max) const;

  size_t num_nodes() const { return nodes_.size(); }

 private:
  struct Node {
    glm::vec3 box_min;
    glm::vec3 box_max;
    uint32_t offset = 0;  // leaf: first triangle in order_; interior: index of the second child
    uint32_t count = 0;   // triangles in a leaf; 0 for an interior node (first child follows it)
  };
  uint32_t Build(uint32_t begin, uint32_t end, const std::vector<glm::vec3>& centroids);
  template <bool kAnyHit>
  std::optional<SynthHit> Traverse(const SynthRay& ray, float t_min, float t_max) const;

  std::vector<Node> nodes_;
  std::vector<uint32_t> order_;          // local triangle indices in leaf order
  std::vector<uint32_t> face_ids_;       // mesh face id of each local triangle
  std::vector<glm::vec3> v0_, v1_, v2_;  // vertices by local triangle
};

}  // namespace vdtm
