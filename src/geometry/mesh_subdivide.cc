#include "geometry/mesh_subdivide.h"

#include <algorithm>
#include <unordered_map>

namespace vdtm {

TriangleMesh SubdivideMesh(const TriangleMesh& mesh, int levels) {
  TriangleMesh out = mesh;
  for (int level = 0; level < levels; ++level) {
    TriangleMesh next;
    next.vertices = out.vertices;
    next.faces.reserve(out.faces.size() * 4);
    std::unordered_map<uint64_t, uint32_t> midpoints;
    midpoints.reserve(out.faces.size() * 2);
    // 0.5 (a + b) is the same double from either side of the edge.
    const auto midpoint = [&](uint32_t a, uint32_t b) {
      const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      const auto [it, added] = midpoints.try_emplace(key, static_cast<uint32_t>(next.vertices.size()));
      if (added) next.vertices.push_back(0.5 * (out.vertices[a] + out.vertices[b]));
      return it->second;
    };
    for (const auto& [a, b, c] : out.faces) {
      const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      next.faces.push_back({a, ab, ca});
      next.faces.push_back({ab, b, bc});
      next.faces.push_back({ca, bc, c});
      next.faces.push_back({ab, bc, ca});
    }
    out = std::move(next);
  }
  return out;
}

}  // namespace vdtm
