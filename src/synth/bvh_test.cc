#include "synth/bvh.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "synth/random.h"
#include "synth/scene.h"

namespace vdtm {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

glm::vec3 Inverse(const glm::vec3& d) {
  return {d.x != 0 ? 1 / d.x : kInf, d.y != 0 ? 1 / d.y : kInf, d.z != 0 ? 1 / d.z : kInf};
}

TEST(IntersectRayBox, HitsMissesAndStartsInside) {
  const glm::vec3 lo(-1, -1, -1), hi(1, 1, 1);
  float t = 0;
  const glm::vec3 d(1, 0.1f, 0);
  EXPECT_TRUE(IntersectRayBox({-5, 0, 0}, Inverse(d), lo, hi, 0, kInf, &t));
  EXPECT_FLOAT_EQ(t, 4.0f);
  EXPECT_FALSE(IntersectRayBox({-5, 3, 0}, Inverse(d), lo, hi, 0, kInf, &t));
  // Behind the origin, or beyond t_max: no hit.
  EXPECT_FALSE(IntersectRayBox({5, 0, 0}, Inverse(d), lo, hi, 0, kInf, &t));
  EXPECT_FALSE(IntersectRayBox({-5, 0, 0}, Inverse(d), lo, hi, 0, 3.9f, &t));
  // From inside, the entry is clamped to t_min.
  EXPECT_TRUE(IntersectRayBox({0, 0, 0}, Inverse(d), lo, hi, 0, kInf, &t));
  EXPECT_EQ(t, 0.0f);
}

TEST(IntersectRayBox, AxisParallelRaysAndSlabPlanes) {
  const glm::vec3 lo(0, 0, 0), hi(1, 1, 1);
  float t = 0;
  const glm::vec3 d(0, 0, 1);  // two zero components: infinite inverses
  EXPECT_TRUE(IntersectRayBox({0.5f, 0.5f, -2}, Inverse(d), lo, hi, 0, kInf, &t));
  EXPECT_FLOAT_EQ(t, 2.0f);
  EXPECT_FALSE(IntersectRayBox({1.5f, 0.5f, -2}, Inverse(d), lo, hi, 0, kInf, &t));
  // Exactly on the x = 0 face plane: 0 * inf must not poison the test.
  EXPECT_TRUE(IntersectRayBox({0.0f, 0.5f, -2}, Inverse(d), lo, hi, 0, kInf, &t));
}

TEST(IntersectRayTriangle, KnownHitMissAndParallel) {
  const glm::vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  const auto t = IntersectRayTriangle({{0.25f, 0.25f, 2}, {0, 0, -1}}, a, b, c, 0, kInf);
  ASSERT_TRUE(t.has_value());
  EXPECT_FLOAT_EQ(*t, 2.0f);
  // Two-sided: from below too.
  EXPECT_TRUE(IntersectRayTriangle({{0.25f, 0.25f, -2}, {0, 0, 1}}, a, b, c, 0, kInf));
  EXPECT_FALSE(IntersectRayTriangle({{0.75f, 0.75f, 2}, {0, 0, -1}}, a, b, c, 0, kInf));
  EXPECT_FALSE(IntersectRayTriangle({{0.25f, 0.25f, 0}, {1, 0, 0}}, a, b, c, -kInf, kInf));
  EXPECT_FALSE(IntersectRayTriangle({{0.25f, 0.25f, 2}, {0, 0, -1}}, a, b, c, 0, 1.5f));
}

// The BVH must agree with testing every triangle, on the real scene and seeded random rays.
TEST(SynthBvh, MatchesBruteForceOnTheScene) {
  const SynthScene scene = BuildSynthScene();
  const SynthBvh bvh(scene.mesh);
  std::vector<glm::vec3> v0, v1, v2;
  for (const auto& f : scene.mesh.faces) {
    v0.emplace_back(scene.mesh.vertices[f[0]]);
    v1.emplace_back(scene.mesh.vertices[f[1]]);
    v2.emplace_back(scene.mesh.vertices[f[2]]);
  }
  SynthRng rng(42);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const glm::vec3 origin(rng.Uniform(-25, 30), rng.Uniform(-25, 25), rng.Uniform(0.1, 15));
    const glm::vec3 target(rng.Uniform(-7, 11), rng.Uniform(-11, 5), rng.Uniform(0, 8));
    const SynthRay ray{origin, target - origin};
    float best = kInf;
    for (size_t f = 0; f < v0.size(); ++f) {
      const auto t = IntersectRayTriangle(ray, v0[f], v1[f], v2[f], 0, kInf);
      if (t && *t < best) best = *t;
    }
    const auto hit = bvh.Intersect(ray, 0, kInf);
    ASSERT_EQ(hit.has_value(), best < kInf) << "ray " << i;
    EXPECT_EQ(bvh.Occluded(ray, 0, kInf), best < kInf);
    if (hit) {
      ++hits;
      EXPECT_EQ(hit->t, best) << "ray " << i;
    }
  }
  EXPECT_GT(hits, 1000);
}

TEST(SynthBvh, SubsetReportsMeshFaceIds) {
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 5}, {1, 0, 5}, {0, 1, 5}};
  mesh.faces = {{0, 1, 2}, {3, 4, 5}};
  const SynthBvh bvh(mesh, {1});
  const auto hit = bvh.Intersect({{0.2f, 0.2f, 10}, {0, 0, -1}}, 0, kInf);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->face, 1u);
  EXPECT_FLOAT_EQ(hit->t, 5.0f);
  EXPECT_FALSE(bvh.Intersect({{0.2f, 0.2f, 4}, {0, 0, -1}}, 0, kInf).has_value());
}

}  // namespace
}  // namespace vdtm
