#include "proxy/proxy_mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "core/error.h"

namespace vdtm {

TriangleMesh MeshRectangle(const Rectangle& rect, double cell) {
  VDTM_CHECK(cell > 0.0);
  const double width = 2.0 * rect.half_size.x, height = 2.0 * rect.half_size.y;
  // A thin strip gets cells no longer than twice its width, so no triangle is a sliver.
  const double shortest = std::min(width, height);
  const double c = std::max(std::min(cell, 2.0 * shortest), cell / 8.0);
  const int nu = std::clamp(static_cast<int>(std::ceil(width / c - 1e-9)), 1, 256);
  const int nv = std::clamp(static_cast<int>(std::ceil(height / c - 1e-9)), 1, 256);
  TriangleMesh mesh;
  const glm::dvec3 origin = rect.center - rect.half_size.x * rect.u - rect.half_size.y * rect.v;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i)
      mesh.vertices.push_back(origin + (width * i / nu) * rect.u + (height * j / nv) * rect.v);
  auto index = [&](int i, int j) { return static_cast<uint32_t>(j * (nu + 1) + i); };
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      // u right, v up, front = u × v towards the viewer: (00, 10, 11) is counter-clockwise.
      mesh.faces.push_back({index(i, j), index(i + 1, j), index(i + 1, j + 1)});
      mesh.faces.push_back({index(i, j), index(i + 1, j + 1), index(i, j + 1)});
    }
  }
  return mesh;
}

TriangleMesh MeshPrimitives(const std::vector<ProxyPrimitive>& primitives, double cell) {
  TriangleMesh mesh;
  double extent = 0.0;
  for (const ProxyPrimitive& p : primitives)
    for (const Rectangle& r : p.Surfaces()) extent = std::max(extent, glm::length(r.center) + glm::length(r.half_size));
  // Vertices closer than this are one vertex (shared edges of a box's faces).
  const double weld = 1e-9 * std::max(extent, 1.0);
  std::map<std::tuple<int64_t, int64_t, int64_t>, uint32_t> welded;
  for (const ProxyPrimitive& p : primitives) {
    for (const Rectangle& r : p.Surfaces()) {
      const TriangleMesh part = MeshRectangle(r, cell);
      std::vector<uint32_t> remap(part.vertices.size());
      for (size_t k = 0; k < part.vertices.size(); ++k) {
        const glm::dvec3& v = part.vertices[k];
        const auto key = std::make_tuple(std::llround(v.x / weld), std::llround(v.y / weld), std::llround(v.z / weld));
        const auto [it, inserted] = welded.emplace(key, static_cast<uint32_t>(mesh.vertices.size()));
        if (inserted) mesh.vertices.push_back(v);
        remap[k] = it->second;
      }
      for (const auto& f : part.faces) mesh.faces.push_back({remap[f[0]], remap[f[1]], remap[f[2]]});
    }
  }
  return mesh;
}

}  // namespace vdtm
