#include "proxy/proxy_fit.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "proxy/model_selection.h"
#include "proxy/plane_detection.h"
#include "proxy/proxy_join.h"
#include "proxy/proxy_mesh.h"
#include "proxy/proxy_test_scene.h"

namespace vdtm {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

TEST(EigenSymmetric3, RecoversAKnownDecomposition) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const glm::dmat3 rotation = glm::mat3_cast(proxy_test::RandomRotation(rng));
    const glm::dvec3 values(-1.0 + trial, 2.0, 2.0 + 0.5 * trial);  // repeated values included
    const glm::dmat3 matrix = rotation * glm::dmat3(values.x, 0, 0, 0, values.y, 0, 0, 0, values.z) *
                              glm::transpose(rotation);
    const SymmetricEigen3 eigen = EigenSymmetric3(matrix);
    for (int i = 0; i < 3; ++i) {
      const glm::dvec3 mv = matrix * eigen.eigenvectors[i];
      EXPECT_NEAR(glm::length(mv - eigen.eigenvalues[i] * eigen.eigenvectors[i]), 0.0, 1e-9);
    }
    EXPECT_LE(eigen.eigenvalues[0], eigen.eigenvalues[1]);
    EXPECT_LE(eigen.eigenvalues[1], eigen.eigenvalues[2]);
  }
}

TEST(FitPlaneLeastSquares, ExactOnCoplanarPoints) {
  const Plane truth{glm::normalize(glm::dvec3(1, -2, 0.5)), 3.0};
  const glm::dvec3 u = glm::normalize(glm::cross(truth.normal, glm::dvec3(0, 0, 1)));
  const glm::dvec3 v = glm::cross(truth.normal, u);
  std::vector<glm::dvec3> points;
  for (int i = 0; i < 10; ++i) points.push_back(truth.normal * truth.offset + double(i % 3) * u + (i * 0.7) * v);
  double rms = 1.0;
  const Plane fit = FitPlaneLeastSquares(points, std::vector<double>(points.size(), 1.0), &rms);
  EXPECT_NEAR(std::abs(glm::dot(fit.normal, truth.normal)), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(fit.offset), 3.0, 1e-9);
  EXPECT_NEAR(rms, 0.0, 1e-7);
}

TEST(Primitives, DistancesAndOutwardBoxFaces) {
  Rectangle rect;
  rect.center = {0, 0, 0};
  rect.u = {1, 0, 0};
  rect.v = {0, 1, 0};
  rect.half_size = {2, 1};
  EXPECT_DOUBLE_EQ(rect.Distance({1, 0.5, 3}), 3.0);
  EXPECT_DOUBLE_EQ(rect.Distance({5, 0, 4}), 5.0);
  OrientedBox box;
  box.center = {1, 2, 3};
  box.half_size = {1, 2, 3};
  EXPECT_DOUBLE_EQ(box.SurfaceDistance({1, 2, 3}), 1.0);
  EXPECT_DOUBLE_EQ(box.SurfaceDistance({4, 2, 3}), 2.0);
  for (const Rectangle& face : box.Faces()) {
    EXPECT_GT(glm::dot(face.Normal(), face.center - box.center), 0.0);
    EXPECT_NEAR(box.SurfaceDistance(face.center), 0.0, 1e-12);
    for (const glm::dvec3& corner : face.Corners()) EXPECT_NEAR(box.SurfaceDistance(corner), 0.0, 1e-12);
  }
  EXPECT_DOUBLE_EQ(box.SurfaceArea(), 2 * (2 * 4 + 4 * 6 + 2 * 6));
}

TEST(ProxyPointWeight, TrackLengthAndErrorCount) {
  EXPECT_EQ(ProxyPointWeight(1, 0.5, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(ProxyPointWeight(2, 0.0, 0.5), 0.5);
  EXPECT_GT(ProxyPointWeight(8, 0.5, 0.5), ProxyPointWeight(3, 0.5, 0.5));
  EXPECT_GT(ProxyPointWeight(4, 0.2, 0.5), ProxyPointWeight(4, 2.0, 0.5));
  EXPECT_DOUBLE_EQ(ProxyPointWeight(4, 3.0, 0.0), 0.75);  // no error scale: track length only
}

TEST(ProxyInputFromReconstruction, CameraUpIsMinusY) {
  Reconstruction model;
  Image image;
  image.image_id = 1;
  // Camera rotated 90° about its z axis: its -y axis maps to world +x.
  image.cam_from_world.rotation = glm::angleAxis(std::numbers::pi / 2, glm::dvec3(0, 0, 1));
  model.images.push_back(image);
  Point3D point;
  point.xyz = {0, 0, 5};
  point.track = {{1, 0}, {1, 1}};
  model.points3D.push_back(point);
  const ProxyInput input = ProxyInputFromReconstruction(model);
  ASSERT_EQ(input.cameras.size(), 1u);
  const glm::dvec3 expected = glm::transpose(image.cam_from_world.RotationMatrix()) * glm::dvec3(0, -1, 0);
  EXPECT_NEAR(glm::length(input.cameras[0].up - expected), 0.0, 1e-12);
  ASSERT_EQ(input.points.size(), 1u);
  EXPECT_NEAR(glm::length(input.points[0].toward_cameras - glm::dvec3(0, 0, -1)), 0.0, 1e-12);
}

TEST(SnapEdgeToPlane, WallsMeetAtTheCorner) {
  // A wall in the x = 0 plane spanning y in [0, 4.6]; a perpendicular wall at y = 5.
  Rectangle wall;
  wall.center = {0, 2.3, 1};
  wall.u = {0, 1, 0};
  wall.v = {0, 0, 1};
  wall.half_size = {2.3, 1};
  const Plane other{{0, 1, 0}, 5.0};
  EXPECT_TRUE(SnapEdgeToPlane(other, 1.0, false, [](const glm::dvec3&) { return true; }, &wall));
  EXPECT_NEAR(wall.center.y + wall.half_size.x, 5.0, 1e-12);
  EXPECT_NEAR(wall.center.y - wall.half_size.x, 0.0, 1e-12);
  // Too far: left alone.
  const Plane far{{0, 1, 0}, 9.0};
  EXPECT_FALSE(SnapEdgeToPlane(far, 1.0, false, [](const glm::dvec3&) { return true; }, &wall));
}

TEST(MeshRectangle, CounterClockwiseFromTheFrontAndNoSlivers) {
  Rectangle rect;
  rect.center = {1, 2, 3};
  rect.u = glm::normalize(glm::dvec3(1, 1, 0));
  rect.v = {0, 0, 1};
  rect.half_size = {5.0, 0.1};
  const TriangleMesh mesh = MeshRectangle(rect, 1.0);
  double worst = 0.0;
  for (const auto& f : mesh.faces) {
    const glm::dvec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], c = mesh.vertices[f[2]];
    const glm::dvec3 n = glm::cross(b - a, c - a);
    EXPECT_GT(glm::dot(n, rect.Normal()), 0.0);
    const double longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
    worst = std::max(worst, longest * longest / glm::length(n));
  }
  EXPECT_LT(worst, 6.0);  // longest edge^2 / (2 area); 2 for a right isosceles triangle
}

// Angle (degrees) and offset difference of the fitted surface nearest to `truth`.
struct FaceMatch {
  double angle_deg = 180.0;
  double offset = 1e300;
};
FaceMatch MatchFace(const Plane& truth, const std::vector<ProxyPrimitive>& primitives) {
  FaceMatch best;
  for (const ProxyPrimitive& p : primitives) {
    for (const Rectangle& r : p.Surfaces()) {
      const glm::dvec3 n = r.Normal();
      const double angle = std::acos(std::clamp(glm::dot(n, truth.normal), -1.0, 1.0)) / kDegree;
      if (angle > 10.0) continue;
      // Offset measured where the fitted surface is: its centre's distance to the true plane.
      const double offset = std::abs(truth.SignedDistance(r.center));
      if (offset < best.offset) best = {angle, offset};
    }
  }
  return best;
}

struct SceneCase {
  uint64_t seed;
  double scale;
  double offset;
  double outliers = 0.08;
};

class ProxyFitOnSyntheticBuilding : public ::testing::TestWithParam<SceneCase> {};

TEST_P(ProxyFitOnSyntheticBuilding, FacesWithinTwoPercentAndTwoDegrees) {
  const SceneCase c = GetParam();
  std::mt19937_64 rng(c.seed);
  proxy_test::SceneOptions options;
  options.seed = c.seed;
  options.rotation = proxy_test::RandomRotation(rng);
  options.scale = c.scale;
  options.translation = c.offset * glm::dvec3(0.3, -0.8, 0.5);
  options.outlier_fraction = c.outliers;
  const proxy_test::Scene scene = proxy_test::MakeScene(options);
  const ProxyFit fit = FitProxy(scene.input, ProxyOptions{});
  ASSERT_GE(fit.winner, 0) << fit.reason;
  if (getenv("PROXY_DEBUG")) {
    for (const Plane& t : scene.true_faces) std::printf("truth n %.3f %.3f %.3f d %.3f\n", t.normal.x, t.normal.y, t.normal.z, t.offset);
    for (const ProxyPrimitive& p : fit.candidates) std::printf("%s n %.3f %.3f %.3f d %.3f support %.1f inliers %zu rect %.2f x %.2f\n", p.name.c_str(), p.plane.normal.x, p.plane.normal.y, p.plane.normal.z, p.plane.offset, p.support, p.inliers.size(), 2*p.rect.half_size.x, 2*p.rect.half_size.y);
  }
  EXPECT_EQ(fit.up_source, "ground");
  EXPECT_LT(std::acos(std::min(1.0, glm::dot(fit.up, scene.up))) / kDegree, 2.0);
  const char* names[] = {"wall -x", "wall +x", "wall -y", "wall +y", "roof", "ground"};
  double worst_angle = 0.0, worst_offset = 0.0;
  for (size_t k = 0; k < scene.true_faces.size(); ++k) {
    const FaceMatch m = MatchFace(scene.true_faces[k], fit.primitives);
    EXPECT_LT(m.angle_deg, 2.0) << names[k];
    EXPECT_LT(m.offset, 0.02 * scene.building_size) << names[k];
    worst_angle = std::max(worst_angle, m.angle_deg);
    worst_offset = std::max(worst_offset, m.offset / scene.building_size);
  }
  std::printf("seed %llu scale %g outliers %g: %s; worst normal %.3f deg, worst offset %.3f%% of the building; %.3f s\n",
              static_cast<unsigned long long>(c.seed), c.scale, c.outliers, fit.reason.c_str(), worst_angle,
              100 * worst_offset, fit.seconds);
  // One block and the ground, nothing for the 25 cm recesses.
  const ModelScore& winner = fit.models[fit.winner];
  EXPECT_LE(winner.members.size(), 6u) << fit.reason;
  // Fronts face the cameras: every triangle has a camera in front of it.
  const TriangleMesh& mesh = fit.mesh;
  ASSERT_FALSE(mesh.faces.empty());
  size_t facing = 0;
  for (const auto& f : mesh.faces) {
    const glm::dvec3 a = mesh.vertices[f[0]], b = mesh.vertices[f[1]], cc = mesh.vertices[f[2]];
    const glm::dvec3 n = glm::cross(b - a, cc - a);
    const glm::dvec3 center = (a + b + cc) / 3.0;
    bool seen = false;
    for (const ProxyCamera& camera : scene.input.cameras) seen |= glm::dot(n, camera.center - center) > 0;
    facing += seen;
  }
  // A box's bottom face (under the ground) is the only part no camera faces.
  EXPECT_GE(facing, mesh.faces.size() * 9 / 10);
}

INSTANTIATE_TEST_SUITE_P(Similarities, ProxyFitOnSyntheticBuilding,
                         ::testing::Values(SceneCase{1, 1.0, 0.0}, SceneCase{2, 0.013, 3.0},
                                           SceneCase{3, 250.0, 1e5}, SceneCase{4, 3.7, -40.0},
                                           SceneCase{5, 0.5, 7.0, 0.3}));

// With few points the box's 10 parameters beat five free planes' 40 (its faces share one density
// and the points cannot tell them apart); with many, the free planes' small gain per point wins.
TEST(ProxyFit, ASparselySampledBuildingComesOutAsABox) {
  std::mt19937_64 rng(11);
  proxy_test::SceneOptions options;
  options.seed = 11;
  options.target_points = 2000;
  options.rotation = proxy_test::RandomRotation(rng);
  options.scale = 7.0;
  const proxy_test::Scene scene = proxy_test::MakeScene(options);
  const ProxyFit fit = FitProxy(scene.input, ProxyOptions{});
  ASSERT_GE(fit.winner, 0);
  EXPECT_EQ(fit.models[fit.winner].family, "box") << fit.reason;
  bool has_box = false;
  for (const ProxyPrimitive& p : fit.primitives) has_box |= p.kind == PrimitiveKind::kBox;
  EXPECT_TRUE(has_box);
  for (size_t k = 0; k < scene.true_faces.size(); ++k) {
    const FaceMatch m = MatchFace(scene.true_faces[k], fit.primitives);
    EXPECT_LT(m.angle_deg, 2.0) << k;
    EXPECT_LT(m.offset, 0.02 * scene.building_size) << k;
  }
  // The box's mesh is closed: every edge is shared by exactly two triangles.
  TriangleMesh box_mesh;
  for (const ProxyPrimitive& p : fit.primitives) {
    if (p.kind == PrimitiveKind::kBox) box_mesh = MeshPrimitives({p}, 0.05 * scene.building_size);
  }
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const auto& f : box_mesh.faces)
    for (int e = 0; e < 3; ++e) ++edges[std::minmax(f[e], f[(e + 1) % 3])];
  for (const auto& [edge, count] : edges) EXPECT_EQ(count, 2);
  std::printf("%s\n", fit.reason.c_str());
}

// Model selection in isolation: a wall, and a recess behind it holding some points.
struct RecessScene {
  std::vector<glm::dvec3> positions;
  std::vector<double> weights;
  std::vector<ProxyPrimitive> candidates;  // 0: wall, 1: recess back plane
};
RecessScene MakeRecess(int recess_points, double depth) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0, 1);
  std::normal_distribution<double> noise(0, 0.01);
  RecessScene s;
  ProxyPrimitive wall;
  wall.name = "wall";
  wall.rect.center = {0, 0, 0};
  wall.rect.u = {1, 0, 0};
  wall.rect.v = {0, 1, 0};
  wall.rect.half_size = {5, 3};
  ProxyPrimitive recess = wall;
  recess.name = "recess";
  recess.rect.center = {0, 0, -depth};
  recess.rect.half_size = {0.6, 0.8};
  for (int i = 0; i < 3000; ++i) {
    s.positions.push_back({(unit(rng) - 0.5) * 10, (unit(rng) - 0.5) * 6, noise(rng)});
    s.weights.push_back(1.0);
    wall.inliers.push_back(i);
  }
  for (int i = 0; i < recess_points; ++i) {
    s.positions.push_back({(unit(rng) - 0.5) * 1.2, (unit(rng) - 0.5) * 1.6, -depth + noise(rng)});
    s.weights.push_back(1.0);
    recess.inliers.push_back(3000 + i);
  }
  wall.support = 3000;
  recess.support = recess_points;
  s.candidates = {wall, recess};
  return s;
}

TEST(ModelSelector, RefusesARecessWithFewPointsAndKeepsOneWithMany) {
  const double sigma = 0.05;  // the modelling tolerance: 5 cm on a 10 m wall
  for (const auto& [points, depth, keep] :
       std::vector<std::tuple<int, double, bool>>{{6, 0.05, false}, {30, 0.05, false}, {6, 0.1, false},
                                                  {12, 0.1, false}, {3, 0.25, false}, {100, 0.05, true},
                                                  {100, 0.1, true}, {12, 0.25, true}}) {
    const RecessScene s = MakeRecess(points, depth);
    const ModelSelector selector(s.positions, s.weights, static_cast<double>(s.positions.size()),
                                 s.candidates, sigma, 10.0 * 6.0 * 2.0);
    std::vector<ModelScore> path;
    int refused = -1;
    selector.GreedyForward("planes", {0, 1}, {}, &path, &refused);
    const bool kept = path.back().members.size() == 2;
    std::printf("recess of %d points at depth %.2f (%.0f sigma): delta BIC %+.1f\n", points, depth, depth / sigma,
                selector.Score({0, 1}).bic - selector.Score({0}).bic);
    EXPECT_EQ(kept, keep) << points << " points at depth " << depth << ": BIC wall "
                          << selector.Score({0}).bic << ", wall + recess " << selector.Score({0, 1}).bic;
    EXPECT_EQ(path.back().members.front(), 0);  // the wall always pays for itself
  }
}

}  // namespace
}  // namespace vdtm
