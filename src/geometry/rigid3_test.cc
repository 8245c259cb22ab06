// Rigid transforms: COLMAP's world->camera convention, inversion and composition.
#include "geometry/rigid3.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace vdtm {
namespace {

void ExpectNear(const glm::dvec3& a, const glm::dvec3& b, double tol) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

Rigid3d RandomRigid(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  const glm::dquat q =
      glm::normalize(glm::dquat(normal(rng), normal(rng), normal(rng), normal(rng)));
  return {q, glm::dvec3(normal(rng), normal(rng), normal(rng)) * 10.0};
}

TEST(Rigid3d, QuaternionIsWxyzAsColmapWritesIt) {
  // COLMAP images.txt "QW QX QY QZ" = (cos 45deg, 0, 0, sin 45deg): 90 degrees about +z, x -> y.
  const double h = std::sqrt(0.5);
  const Rigid3d cam_from_world{glm::dquat(h, 0.0, 0.0, h), glm::dvec3(1.0, 2.0, 3.0)};
  ExpectNear(cam_from_world * glm::dvec3(1.0, 0.0, 0.0), glm::dvec3(1.0, 3.0, 3.0), 1e-15);
  const glm::dmat3 r = cam_from_world.RotationMatrix();
  ExpectNear(r * glm::dvec3(0.0, 1.0, 0.0), glm::dvec3(-1.0, 0.0, 0.0), 1e-15);
}

TEST(Rigid3d, CameraCenterIsMinusRTransposeT) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d cam_from_world = RandomRigid(rng);
    const glm::dvec3 center =
        -(glm::transpose(cam_from_world.RotationMatrix()) * cam_from_world.translation);
    ExpectNear(cam_from_world.Inverse().translation, center, 1e-12);
    // The centre maps to the camera origin.
    ExpectNear(cam_from_world * center, glm::dvec3(0.0), 1e-12);
  }
}

TEST(Rigid3d, InverseAndCompositionRoundTrip) {
  std::mt19937 rng(11);
  std::normal_distribution<double> normal(0.0, 5.0);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d b_from_a = RandomRigid(rng);
    const Rigid3d c_from_b = RandomRigid(rng);
    const glm::dvec3 point_in_a(normal(rng), normal(rng), normal(rng));
    ExpectNear(b_from_a.Inverse() * (b_from_a * point_in_a), point_in_a, 1e-12);
    ExpectNear((c_from_b * b_from_a) * point_in_a, c_from_b * (b_from_a * point_in_a), 1e-12);
    const Rigid3d identity = b_from_a.Inverse() * b_from_a;
    ExpectNear(identity * point_in_a, point_in_a, 1e-12);
    ExpectNear(b_from_a.RotationMatrix() * point_in_a + b_from_a.translation, b_from_a * point_in_a,
               1e-12);
  }
}

TEST(Rigid3d, DefaultIsIdentity) {
  const Rigid3d identity;
  ExpectNear(identity * glm::dvec3(1.5, -2.0, 7.0), glm::dvec3(1.5, -2.0, 7.0), 0.0);
}

}  // namespace
}  // namespace vdtm
