// Test support (header-only, for tests and benchmarks only): small meshes.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

#include "geometry/mesh.h"

namespace vdtm::testing {

// An axis-aligned box, 12 triangles, counter-clockwise seen from outside.
inline TriangleMesh MakeBox(const glm::dvec3& lo, const glm::dvec3& hi) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.push_back({(i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z});
  }
  const uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    mesh.faces.push_back({q[0], q[1], q[2]});
    mesh.faces.push_back({q[0], q[2], q[3]});
  }
  return mesh;
}

}  // namespace vdtm::testing
