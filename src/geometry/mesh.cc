#include "geometry/mesh.h"

#include <algorithm>
#include <string>

#include "core/error.h"

namespace vdtm {

void BoundingBox::Extend(const glm::dvec3& p) {
  if (empty) {
    min = p;
    max = p;
    empty = false;
    return;
  }
  min = glm::min(min, p);
  max = glm::max(max, p);
}

double BoundingBox::Diagonal() const { return empty ? 0.0 : glm::length(max - min); }

BoundingBox ComputeBoundingBox(const TriangleMesh& mesh) {
  BoundingBox box;
  for (const glm::dvec3& p : mesh.vertices) box.Extend(p);
  return box;
}

bool IsDegenerateFace(const TriangleMesh& mesh, const std::array<uint32_t, 3>& face) {
  const auto [i0, i1, i2] = face;
  if (i0 == i1 || i1 == i2 || i0 == i2) return true;
  const size_t n = mesh.vertices.size();
  VDTM_CHECK_MSG(i0 < n && i1 < n && i2 < n,
                 "face index out of range (" + std::to_string(n) + " vertices)");
  // Edges relative to one corner, so large (geo-registered) coordinates cancel before the
  // cross product instead of inside it.
  const glm::dvec3 e01 = mesh.vertices[i1] - mesh.vertices[i0];
  const glm::dvec3 e02 = mesh.vertices[i2] - mesh.vertices[i0];
  const glm::dvec3 e12 = mesh.vertices[i2] - mesh.vertices[i1];
  const double longest_sq =
      std::max({glm::dot(e01, e01), glm::dot(e02, e02), glm::dot(e12, e12)});
  // |cross| is twice the area; comparing against the squared longest edge keeps the test
  // independent of the mesh's scale (a sliver is a sliver in millimetres or kilometres).
  const double area = 0.5 * glm::length(glm::cross(e01, e02));
  return area <= 1e-12 * longest_sq;
}

}  // namespace vdtm
