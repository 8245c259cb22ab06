// A triangle mesh in world coordinates (double, since COLMAP scenes may be geo-registered with
// large coordinates; renderers re-centre before converting to float).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace vdtm {

struct TriangleMesh {
  std::vector<glm::dvec3> vertices;
  std::vector<std::array<uint32_t, 3>> faces;  // counter-clockwise seen from the front
};

struct BoundingBox {
  glm::dvec3 min{0.0};
  glm::dvec3 max{0.0};
  bool empty = true;

  void Extend(const glm::dvec3& p);
  glm::dvec3 Center() const { return 0.5 * (min + max); }
  glm::dvec3 Extent() const { return max - min; }
  double Diagonal() const;
};

BoundingBox ComputeBoundingBox(const TriangleMesh& mesh);

// True when the face has repeated indices or (numerically) zero area relative to its size.
bool IsDegenerateFace(const TriangleMesh& mesh, const std::array<uint32_t, 3>& face);

}  // namespace vdtm
