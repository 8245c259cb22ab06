#include "relief/relief_subdivide.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "core/error.h"

namespace vdtm {
namespace {

using EdgeKey = std::pair<uint32_t, uint32_t>;

struct EdgeInfo {
  double target = INFINITY;
  int segments = 1;
  uint32_t first = 0;  // index of the vertex after the lower endpoint
  int faces = 0;
  glm::dvec3 normal_a{0.0}, normal_b{0.0};  // of the first two faces met
};

EdgeKey Key(uint32_t a, uint32_t b) { return a < b ? EdgeKey{a, b} : EdgeKey{b, a}; }

glm::dvec3 FaceNormal(const TriangleMesh& m, const std::array<uint32_t, 3>& f) {
  const glm::dvec3 n = glm::cross(m.vertices[f[1]] - m.vertices[f[0]], m.vertices[f[2]] - m.vertices[f[0]]);
  const double len = glm::length(n);
  return len > 0.0 ? n / len : glm::dvec3(0.0);
}

std::map<EdgeKey, EdgeInfo> CollectEdges(const TriangleMesh& proxy, const std::vector<double>& target,
                                         int max_segments) {
  std::map<EdgeKey, EdgeInfo> edges;
  for (size_t f = 0; f < proxy.faces.size(); ++f) {
    const auto& face = proxy.faces[f];
    if (IsDegenerateFace(proxy, face)) continue;
    const glm::dvec3 n = FaceNormal(proxy, face);
    for (int e = 0; e < 3; ++e) {
      EdgeInfo& info = edges[Key(face[e], face[(e + 1) % 3])];
      info.target = std::min(info.target, target[f]);
      (info.faces == 0 ? info.normal_a : info.normal_b) = n;
      ++info.faces;
    }
  }
  for (auto& [key, info] : edges) {
    const double len = glm::length(proxy.vertices[key.second] - proxy.vertices[key.first]);
    const double want = std::isfinite(info.target) && info.target > 0.0 ? std::ceil(len / info.target) : 1.0;
    info.segments = static_cast<int>(std::clamp(want, 1.0, static_cast<double>(max_segments)));
  }
  return edges;
}

// The k-th of `edge`'s segments+1 vertices counted from `from`.
uint32_t EdgeVertex(const std::map<EdgeKey, EdgeInfo>& edges, uint32_t from, uint32_t to, int k) {
  const EdgeInfo& e = edges.at(Key(from, to));
  const int i = from < to ? k : e.segments - k;
  if (i == 0) return std::min(from, to);
  if (i == e.segments) return std::max(from, to);
  return e.first + static_cast<uint32_t>(i - 1);
}

// Adds the grid of one face: `index(i, j)` of the point A + i/n (B - A) + j/n (C - A).
void GridFace(const std::array<uint32_t, 3>& f, const std::map<EdgeKey, EdgeInfo>& edges, ReliefGrid* grid,
              const glm::dvec3& normal) {
  TriangleMesh& m = grid->mesh;
  const int n_ab = edges.at(Key(f[0], f[1])).segments, n_bc = edges.at(Key(f[1], f[2])).segments;
  const int n_ca = edges.at(Key(f[2], f[0])).segments;
  const int n = std::max({n_ab, n_bc, n_ca});
  const glm::dvec3 a = m.vertices[f[0]], b = m.vertices[f[1]], c = m.vertices[f[2]];
  std::vector<uint32_t> index(static_cast<size_t>(n + 1) * (n + 1), 0);
  const auto at = [&](int i, int j) -> uint32_t& { return index[static_cast<size_t>(i) * (n + 1) + j]; };
  const auto snap = [n](int t, int segments) { return static_cast<int>(std::lround(double(t) * segments / n)); };
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; i + j <= n; ++j) {
      if (j == 0) {
        at(i, j) = EdgeVertex(edges, f[0], f[1], snap(i, n_ab));
      } else if (i == 0) {
        at(i, j) = EdgeVertex(edges, f[2], f[0], n_ca - snap(j, n_ca));
      } else if (i + j == n) {
        at(i, j) = EdgeVertex(edges, f[1], f[2], snap(j, n_bc));
      } else {
        at(i, j) = static_cast<uint32_t>(m.vertices.size());
        m.vertices.push_back(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
        grid->fixed.push_back(0);
        grid->normal.push_back(normal);
      }
    }
  }
  const auto add = [&](uint32_t p, uint32_t q, uint32_t r) {
    if (p != q && q != r && r != p) m.faces.push_back({p, q, r});
  };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; i + j < n; ++j) {
      add(at(i, j), at(i + 1, j), at(i, j + 1));
      if (i + j < n - 1) add(at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
}

}  // namespace

size_t ReliefGridFaces(const TriangleMesh& proxy, const std::vector<double>& target_edge,
                       int max_segments) {
  const std::map<EdgeKey, EdgeInfo> edges = CollectEdges(proxy, target_edge, max_segments);
  size_t faces = 0;
  for (const auto& f : proxy.faces) {
    if (IsDegenerateFace(proxy, f)) continue;
    const size_t n = std::max({edges.at(Key(f[0], f[1])).segments, edges.at(Key(f[1], f[2])).segments,
                               edges.at(Key(f[2], f[0])).segments});
    faces += n * n;
  }
  return faces;
}

ReliefGrid SubdivideForRelief(const TriangleMesh& proxy, const std::vector<double>& target_edge,
                              int max_segments, double crease_deg) {
  VDTM_CHECK(target_edge.size() == proxy.faces.size() && max_segments >= 1);
  std::map<EdgeKey, EdgeInfo> edges = CollectEdges(proxy, target_edge, max_segments);
  ReliefGrid grid;
  grid.mesh.vertices = proxy.vertices;
  grid.fixed.assign(proxy.vertices.size(), 0);
  grid.normal.assign(proxy.vertices.size(), glm::dvec3(0.0));
  const double cos_crease = std::cos(crease_deg * M_PI / 180.0);
  for (auto& [key, info] : edges) {
    info.first = static_cast<uint32_t>(grid.mesh.vertices.size());
    const bool fixed = info.faces != 2 || glm::dot(info.normal_a, info.normal_b) < cos_crease;
    const glm::dvec3 p = proxy.vertices[key.first], q = proxy.vertices[key.second];
    const glm::dvec3 normal = info.normal_a + (info.faces == 2 ? info.normal_b : glm::dvec3(0.0));
    for (int k = 1; k < info.segments; ++k) {
      grid.mesh.vertices.push_back(p + (q - p) * (double(k) / info.segments));
      grid.fixed.push_back(fixed ? 1 : 0);
      grid.normal.push_back(normal);
    }
    if (fixed) grid.fixed[key.first] = grid.fixed[key.second] = 1;
  }
  for (const auto& f : proxy.faces) {
    if (IsDegenerateFace(proxy, f)) continue;
    const glm::dvec3 n = FaceNormal(proxy, f);
    for (uint32_t v : f) grid.normal[v] += n;
    GridFace(f, edges, &grid, n);
  }
  for (size_t v = 0; v < grid.normal.size(); ++v) {
    const double len = glm::length(grid.normal[v]);
    if (len > 0.0) grid.normal[v] /= len;
    else grid.fixed[v] = 1;
  }
  return grid;
}

}  // namespace vdtm
