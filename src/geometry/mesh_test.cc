#include "geometry/mesh.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

namespace vdtm {
namespace {

TriangleMesh Cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back(glm::dvec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  // Two triangles per side.
  const int quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& q : quads) {
    m.faces.push_back({static_cast<uint32_t>(q[0]), static_cast<uint32_t>(q[1]), static_cast<uint32_t>(q[2])});
    m.faces.push_back({static_cast<uint32_t>(q[0]), static_cast<uint32_t>(q[2]), static_cast<uint32_t>(q[3])});
  }
  return m;
}

TEST(PlanarRegions, CubeSidesAreTheRegions) {
  const std::vector<int32_t> region = PlanarRegions(Cube());
  ASSERT_EQ(region.size(), 12u);
  for (int side = 0; side < 6; ++side) EXPECT_EQ(region[2 * side], region[2 * side + 1]);
  EXPECT_EQ(std::set<int32_t>(region.begin(), region.end()).size(), 6u);
  EXPECT_EQ(region[0], 0);  // ids in order of first face
}

TEST(PlanarRegions, GridFacadeIsOneRegionAndBentGridIsTwo) {
  // A 10 x 10 grid of quads in z = 0, then the same with its right half bent by 5 degrees.
  for (const double bend_deg : {0.0, 5.0}) {
    TriangleMesh m;
    const int n = 10;
    for (int y = 0; y <= n; ++y) {
      for (int x = 0; x <= n; ++x) {
        const double dx = std::max(0, x - n / 2);
        m.vertices.push_back(glm::dvec3(std::min(x, n / 2) + dx * std::cos(bend_deg * M_PI / 180), y,
                                        dx * std::sin(bend_deg * M_PI / 180)));
      }
    }
    const auto id = [&](int x, int y) { return static_cast<uint32_t>(y * (n + 1) + x); };
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        m.faces.push_back({id(x, y), id(x + 1, y), id(x + 1, y + 1)});
        m.faces.push_back({id(x, y), id(x + 1, y + 1), id(x, y + 1)});
      }
    }
    const std::vector<int32_t> region = PlanarRegions(m);
    EXPECT_EQ(std::set<int32_t>(region.begin(), region.end()).size(), bend_deg == 0.0 ? 1u : 2u);
  }
}

TEST(PlanarRegions, FineCurvedSurfaceDoesNotMergeIntoOne) {
  // A cylinder of 360 facets: neighbours differ by 1 degree, within the angle; the region is
  // compared with its first face, so it stops after a degree.
  TriangleMesh m;
  const int n = 360;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    m.vertices.push_back(glm::dvec3(std::cos(a), std::sin(a), 0.0));
    m.vertices.push_back(glm::dvec3(std::cos(a), std::sin(a), 1.0));
  }
  for (int i = 0; i < n; ++i) {
    const uint32_t a = 2 * i, b = 2 * ((i + 1) % n);
    m.faces.push_back({a, b, b + 1});
    m.faces.push_back({a, b + 1, a + 1});
  }
  const std::vector<int32_t> region = PlanarRegions(m);
  EXPECT_GE(std::set<int32_t>(region.begin(), region.end()).size(), 180u);
}

}  // namespace
}  // namespace vdtm
