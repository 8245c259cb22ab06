#include "geometry/mesh.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"
#include "core/numbers.h"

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

namespace vdtm {

std::vector<int32_t> PlanarRegions(const TriangleMesh& mesh, double max_angle_deg,
                                   double max_distance_fraction) {
  const size_t faces = mesh.faces.size();
  std::vector<int32_t> region(faces, -1);
  std::vector<glm::dvec3> normals(faces, glm::dvec3(0.0));
  for (size_t f = 0; f < faces; ++f) {
    if (IsDegenerateFace(mesh, mesh.faces[f])) continue;
    const auto& v = mesh.faces[f];
    const glm::dvec3 c = glm::cross(mesh.vertices[v[1]] - mesh.vertices[v[0]], mesh.vertices[v[2]] - mesh.vertices[v[0]]);
    const double length = glm::length(c);
    if (length > 0.0) normals[f] = c / length;
  }
  // Faces by edge: (smaller vertex, larger vertex, face), sorted, so the faces of an edge are
  // neighbours in the list.
  struct EdgeFace {
    uint64_t key;
    uint32_t face;
  };
  std::vector<EdgeFace> edges;
  edges.reserve(3 * faces);
  for (size_t f = 0; f < faces; ++f) {
    if (normals[f] == glm::dvec3(0.0)) continue;
    const auto& v = mesh.faces[f];
    for (int e = 0; e < 3; ++e) {
      const uint64_t a = std::min(v[e], v[(e + 1) % 3]), b = std::max(v[e], v[(e + 1) % 3]);
      edges.push_back({a << 32 | b, static_cast<uint32_t>(f)});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const EdgeFace& x, const EdgeFace& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  // Adjacency as offsets into `edges`: each face's three edges, found by binary search.
  const auto neighbours_of = [&](uint32_t f, auto&& visit) {
    const auto& v = mesh.faces[f];
    for (int e = 0; e < 3; ++e) {
      const uint64_t a = std::min(v[e], v[(e + 1) % 3]), b = std::max(v[e], v[(e + 1) % 3]);
      const uint64_t key = a << 32 | b;
      auto it = std::lower_bound(edges.begin(), edges.end(), key,
                                 [](const EdgeFace& x, uint64_t k) { return x.key < k; });
      for (; it != edges.end() && it->key == key; ++it) {
        if (it->face != f) visit(it->face);
      }
    }
  };
  const BoundingBox box = ComputeBoundingBox(mesh);
  const double tolerance = max_distance_fraction * (box.empty ? 0.0 : box.Diagonal());
  const double min_cos = std::cos(max_angle_deg * kPi / 180.0);
  int32_t next = 0;
  std::vector<uint32_t> queue;
  for (size_t seed = 0; seed < faces; ++seed) {
    if (region[seed] >= 0) continue;
    const int32_t id = next++;
    region[seed] = id;
    const glm::dvec3 n = normals[seed];
    if (n == glm::dvec3(0.0)) continue;
    const double w = glm::dot(n, mesh.vertices[mesh.faces[seed][0]]);
    queue.assign(1, static_cast<uint32_t>(seed));
    for (size_t head = 0; head < queue.size(); ++head) {
      neighbours_of(queue[head], [&](uint32_t f) {
        if (region[f] >= 0 || glm::dot(normals[f], n) < min_cos) return;
        for (uint32_t corner : mesh.faces[f]) {
          if (std::abs(glm::dot(n, mesh.vertices[corner]) - w) > tolerance) return;
        }
        region[f] = id;
        queue.push_back(f);
      });
    }
  }
  return region;
}

}  // namespace vdtm
