// The proxy resampled for relief (relief_subdivide.h): a closed box stays closed whatever each
// face's target, the surface is unchanged, edges meet their targets, and the box's edges (creases)
// are fixed while the faces' insides are free.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "relief/relief_subdivide.h"

namespace vdtm {
namespace {

TriangleMesh UnitBox() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back(glm::dvec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

double Area(const TriangleMesh& m) {
  double area = 0.0;
  for (const auto& f : m.faces) {
    area += 0.5 * glm::length(glm::cross(m.vertices[f[1]] - m.vertices[f[0]], m.vertices[f[2]] - m.vertices[f[0]]));
  }
  return area;
}

TEST(ReliefSubdivide, ClosedBoxStaysClosedWithMixedTargets) {
  const TriangleMesh box = UnitBox();
  std::mt19937 random(7);
  std::uniform_real_distribution<double> target(0.02, 0.5);
  std::vector<double> targets(box.faces.size());
  for (double& t : targets) t = target(random);
  targets[3] = INFINITY;  // one face left as it is, its neighbours split finely
  const ReliefGrid grid = SubdivideForRelief(box, targets, 512);
  std::map<std::pair<uint32_t, uint32_t>, int> edge_uses;
  for (const auto& f : grid.mesh.faces) {
    for (int e = 0; e < 3; ++e) ++edge_uses[{std::min(f[e], f[(e + 1) % 3]), std::max(f[e], f[(e + 1) % 3])}];
  }
  for (const auto& [edge, uses] : edge_uses) ASSERT_EQ(uses, 2) << edge.first << "-" << edge.second;
  EXPECT_NEAR(Area(grid.mesh), 6.0, 1e-9);
  EXPECT_GT(grid.mesh.faces.size(), 1000u);
  EXPECT_EQ(ReliefGridFaces(box, targets, 512) >= grid.mesh.faces.size(), true);
}

TEST(ReliefSubdivide, CreasesAreFixedAndFacesFree) {
  const TriangleMesh box = UnitBox();
  const ReliefGrid grid = SubdivideForRelief(box, std::vector<double>(box.faces.size(), 0.1), 512);
  size_t free_vertices = 0;
  for (size_t v = 0; v < grid.mesh.vertices.size(); ++v) {
    const glm::dvec3 p = grid.mesh.vertices[v];
    int on_box_planes = 0;
    for (int a = 0; a < 3; ++a) on_box_planes += (std::abs(p[a]) < 1e-12 || std::abs(p[a] - 1.0) < 1e-12);
    // On a box edge (two planes) or corner (three): fixed; inside a face: free, normal the face's.
    EXPECT_EQ(grid.fixed[v] != 0, on_box_planes >= 2) << p.x << " " << p.y << " " << p.z;
    if (on_box_planes == 1) {
      ++free_vertices;
      EXPECT_NEAR(glm::length(grid.normal[v]), 1.0, 1e-9);
    }
  }
  EXPECT_GT(free_vertices, 6u * 64u);
  for (const auto& f : grid.mesh.faces) {
    for (int e = 0; e < 3; ++e) {
      EXPECT_LE(glm::length(grid.mesh.vertices[f[e]] - grid.mesh.vertices[f[(e + 1) % 3]]), 0.1 * std::sqrt(2.0) + 1e-9);
    }
  }
}

}  // namespace
}  // namespace vdtm
