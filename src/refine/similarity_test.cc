// Umeyama's similarity fit, pose comparison under a gauge change, and --align-mesh's ICP on a box
// moved by a known similarity.
#include "refine/similarity.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "refine/mesh_alignment.h"
#include "testing/meshes.h"

namespace vdtm {
namespace {

Similarity3d KnownSimilarity() {
  Similarity3d s;
  s.scale = 1.7;
  s.rotation = glm::normalize(glm::dquat(0.9, 0.2, -0.3, 0.1));
  s.translation = glm::dvec3(1e6, -2e5, 30.0);  // geo-registered magnitudes
  return s;
}

TEST(FitSimilarity, RecoversAKnownSimilarity) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  const Similarity3d truth = KnownSimilarity();
  std::vector<glm::dvec3> from, to;
  for (int i = 0; i < 50; ++i) {
    from.emplace_back(u(rng), u(rng), u(rng));
    to.push_back(truth * from.back());
  }
  const auto fit = FitSimilarity(from, to);
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR(fit->scale, truth.scale, 1e-9);
  EXPECT_LT(RotationAngleDegrees(fit->rotation, truth.rotation), 1e-7);
  EXPECT_LT(glm::length(fit->translation - truth.translation), 1e-6);
  const Similarity3d back = fit->Inverse();
  EXPECT_LT(glm::length(back * to[3] - from[3]), 1e-8);
}

TEST(FitSimilarity, RejectsDegenerateInput) {
  EXPECT_FALSE(FitSimilarity({{0, 0, 0}, {1, 0, 0}}, {{0, 0, 0}, {1, 0, 0}}).has_value());
  EXPECT_FALSE(FitSimilarity({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}})
                   .has_value());
}

TEST(FitSimilarityRobust, IgnoresAFifthOfPairsFarOff) {
  // 200 pairs within 1 mm of the truth, 40 dragged by up to 2 m: the least-squares fit tilts,
  // the Cauchy-reweighted one stays within 0.1 mm (the refinement's datum, refine.h).
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  std::normal_distribution<double> noise(0.0, 1e-3);
  const Similarity3d truth = KnownSimilarity();
  std::vector<glm::dvec3> from, to;
  for (int i = 0; i < 240; ++i) {
    from.emplace_back(u(rng), u(rng), u(rng));
    const double drag = i % 6 == 0 ? 0.2 : 0.0;
    to.push_back(truth * from.back() +
                 glm::dvec3(noise(rng), noise(rng), noise(rng)) + drag * glm::dvec3(u(rng), u(rng), u(rng)));
  }
  const auto plain = FitSimilarity(from, to);
  const auto robust = FitSimilarityRobust(from, to);
  ASSERT_TRUE(plain.has_value() && robust.has_value());
  const auto error = [&](const Similarity3d& s) {
    double worst = 0.0;
    for (const glm::dvec3& p : from) worst = std::max(worst, glm::length(s * p - truth * p));
    return worst;
  };
  std::printf("largest error over the points: least squares %.3g, robust %.3g (scale %.3g)\n",
              error(*plain), error(robust->b_from_a), robust->residual_scale);
  EXPECT_GT(error(*plain), 1e-2);
  EXPECT_LT(error(robust->b_from_a), 1e-3);
  EXPECT_LT(robust->median_residual, 3e-3);
}

TEST(FitSimilarityWeighted, ZeroWeightsLeaveOutTheirPairs) {
  const Similarity3d truth = KnownSimilarity();
  std::vector<glm::dvec3> from = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {0, 0, 3}, {5, 5, 5}};
  std::vector<glm::dvec3> to;
  for (const glm::dvec3& p : from) to.push_back(truth * p);
  to.back() += glm::dvec3(100.0, 0.0, 0.0);
  const auto fit = FitSimilarityWeighted(from, to, {1, 1, 1, 1, 0});
  ASSERT_TRUE(fit.has_value());
  EXPECT_NEAR(fit->scale, truth.scale, 1e-9);
  EXPECT_LT(RotationAngleDegrees(fit->rotation, truth.rotation), 1e-7);
  EXPECT_FALSE(FitSimilarityWeighted(from, to, {1, 1, -1, 1, 1}).has_value());
}

TEST(ComparePoses, ZeroUnderAGaugeChange) {
  Reconstruction truth;
  for (uint32_t i = 0; i < 8; ++i) {
    Image image;
    image.image_id = i + 1;
    image.name = std::string("p").append(std::to_string(i));  // GCC 12 bug 105329 otherwise
    const double a = 0.7 * i;
    image.cam_from_world.rotation =
        glm::normalize(glm::dquat(std::cos(a), 0.1, std::sin(a), 0.05 * i));
    const glm::dvec3 center(10 * std::cos(a), 10 * std::sin(a), 2.0 + 0.3 * i);
    image.cam_from_world.translation = -(image.cam_from_world.rotation * center);
    truth.images.push_back(image);
  }
  // The same rig in another frame: x' = S x, so cam_from_world' = cam_from_world * S^-1 (up to
  // the scale, which multiplies the translation).
  const Similarity3d s = KnownSimilarity();
  Reconstruction moved = truth;
  for (Image& image : moved.images) {
    const glm::dvec3 center = s * image.CenterInWorld();
    image.cam_from_world.rotation = image.cam_from_world.rotation * glm::conjugate(s.rotation);
    image.cam_from_world.translation = -(image.cam_from_world.rotation * center);
  }
  const PoseComparison c = ComparePoses(moved, truth);
  EXPECT_EQ(c.matched, 8u);
  EXPECT_LT(c.median_rotation_deg, 1e-6);
  EXPECT_LT(c.median_center_error, 1e-6);
}

TEST(ClosestPointOnTriangle, RegionsOfTheTriangle) {
  const glm::dvec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_LT(glm::length(ClosestPointOnTriangle({0.2, 0.2, 5}, a, b, c) - glm::dvec3(0.2, 0.2, 0)),
            1e-15);
  EXPECT_EQ(ClosestPointOnTriangle({-1, -1, 0}, a, b, c), a);
  EXPECT_EQ(ClosestPointOnTriangle({0.5, -2, 1}, a, b, c), glm::dvec3(0.5, 0, 0));
  const glm::dvec3 q = ClosestPointOnTriangle({1, 1, 0}, a, b, c);
  EXPECT_NEAR(q.x, 0.5, 1e-12);
  EXPECT_NEAR(q.y, 0.5, 1e-12);
}

TEST(AlignMeshToPoints, RecoversASmallSimilarity) {
  // Points on a box of 4 x 3 x 2 (an asymmetric box: a unique fit); the proxy is the same box
  // moved by a small similarity; alignment must move it back.
  const TriangleMesh truth_box = testing::MakeBox({0, 0, 0}, {4, 3, 2});
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<glm::dvec3> points;
  for (int i = 0; i < 3000; ++i) {
    const auto& face = truth_box.faces[i % truth_box.faces.size()];
    double r1 = u(rng), r2 = u(rng);
    if (r1 + r2 > 1) {
      r1 = 1 - r1;
      r2 = 1 - r2;
    }
    const glm::dvec3 a = truth_box.vertices[face[0]], b = truth_box.vertices[face[1]],
                     c = truth_box.vertices[face[2]];
    points.push_back(a + r1 * (b - a) + r2 * (c - a));
  }
  Similarity3d offset;
  offset.scale = 1.03;
  offset.rotation = glm::angleAxis(0.04, glm::normalize(glm::dvec3(0.3, 1.0, 0.2)));
  offset.translation = glm::dvec3(0.1, -0.05, 0.08);
  TriangleMesh proxy = truth_box;
  for (glm::dvec3& v : proxy.vertices) v = offset * v;
  const MeshAlignment alignment = AlignMeshToPoints(proxy, points);
  EXPECT_GT(alignment.median_distance_before, 0.01);
  EXPECT_LT(alignment.median_distance_after, 1e-6);
  for (size_t i = 0; i < proxy.vertices.size(); ++i) {
    EXPECT_LT(glm::length(alignment.aligned_from_mesh * proxy.vertices[i] - truth_box.vertices[i]),
              1e-5);
  }
}

}  // namespace
}  // namespace vdtm
