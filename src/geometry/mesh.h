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

namespace vdtm {

// Planar regions: maximal sets of edge-connected triangles (sharing two vertex indices) that lie
// in one plane: a quad's two triangles, a façade meshed as a grid. Grown from each region's first
// face (lowest index): a face joins when its normal is within `max_angle_deg` of that face's and
// its corners lie within `max_distance_fraction` of the mesh's bounding-box diagonal from its
// plane (comparing with the first face, not the neighbour, keeps a finely tessellated curved
// surface from joining into one region). Returns a region id per face, ids counting from 0 in
// order of first face; degenerate faces are regions of their own.
std::vector<int32_t> PlanarRegions(const TriangleMesh& mesh, double max_angle_deg = 1.0,
                                   double max_distance_fraction = 1e-3);

}  // namespace vdtm
