#include "path/auto_path.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/numbers.h"
#include "geometry/pinhole.h"

namespace vdtm {
namespace {

// Cameras at the given azimuths (degrees, in the world's x-y plane, z up) around the origin,
// `radius` away and `height` up, looking level at the axis (so their up is the world's).
Reconstruction Cameras(const std::vector<double>& azimuths_deg, double radius, double height) {
  Reconstruction model;
  model.cameras.push_back(Camera{1, CameraModelId::kPinhole, 640, 480, {500, 500, 320, 240}});
  for (size_t i = 0; i < azimuths_deg.size(); ++i) {
    const double a = azimuths_deg[i] * kPi / 180.0;
    Image image;
    image.image_id = static_cast<uint32_t>(i + 1);
    image.camera_id = 1;
    image.name = "img_" + std::to_string(100 + i);
    const glm::dvec3 eye(radius * std::cos(a), radius * std::sin(a), height);
    image.cam_from_world = LookAt(eye, glm::dvec3(0.0, 0.0, height), glm::dvec3(0, 0, 1));
    model.images.push_back(image);
  }
  model.RebuildIndex();
  return model;
}

BoundingBox UnitBox() {
  BoundingBox box;
  box.Extend(glm::dvec3(-1.0));
  box.Extend(glm::dvec3(1.0));
  return box;
}

TEST(AngularCoverage, GapAcrossTheWrapAround) {
  // Photos from 150 to 250 degrees: the largest gap (260 degrees) runs through 0.
  const Reconstruction model = Cameras({150, 170, 200, 230, 250}, 10.0, 1.0);
  const AngularCoverage c = AnalyzeAngularCoverage(model, UnitBox());
  EXPECT_NEAR(c.largest_gap_deg, 260.0, 1e-6);
  EXPECT_NEAR(c.span_deg, 100.0, 1e-6);
  EXPECT_FALSE(c.surrounds);
}

TEST(AngularCoverage, RingWithOneWideGapIsNotSurrounded) {
  std::vector<double> ring;
  for (int a = 0; a < 360; a += 30) {
    if (a != 90 && a != 120) ring.push_back(a);  // a 90 degree gap from 60 to 150
  }
  EXPECT_FALSE(AnalyzeAngularCoverage(Cameras(ring, 10.0, 1.0), UnitBox()).surrounds);
  ring.push_back(105);  // now no gap wider than 45 degrees
  const AngularCoverage c = AnalyzeAngularCoverage(Cameras(ring, 10.0, 1.0), UnitBox());
  EXPECT_TRUE(c.surrounds);
  EXPECT_NEAR(c.largest_gap_deg, 45.0, 1e-6);
}

TEST(AutoPath, ArcGoesThereAndBackOverTheCameras) {
  // A façade capture: 7 photos over 90 degrees.
  Reconstruction model = Cameras({-45, -30, -15, 0, 15, 30, 45}, 10.0, 2.0);
  const AutoPath chosen = MakeAutoPath(model, UnitBox());
  ASSERT_FALSE(chosen.coverage.surrounds);
  const auto* arc = dynamic_cast<const ArcPath*>(chosen.path.get());
  ASSERT_NE(arc, nullptr);
  EXPECT_TRUE(arc->closed());
  EXPECT_NEAR(arc->span(), 0.5 * kPi, 1e-9);
  const auto center = [&](double t) { return arc->At(t).cam_from_world.Inverse().translation; };
  const auto azimuth = [&](double t) {
    const glm::dvec3 c = center(t);
    return std::atan2(c.y, c.x) * 180.0 / kPi;
  };
  // Starts at one end, turns at the other at t = 1/2, and is back at t = 1.
  EXPECT_NEAR(std::abs(azimuth(0.0)), 45.0, 1e-6);
  EXPECT_NEAR(azimuth(0.5), -azimuth(0.0), 1e-6);
  EXPECT_LT(glm::length(center(1.0) - center(0.0)), 1e-9);
  // At the photos' distance from the axis and height, looking at the subject.
  for (double t : {0.0, 0.2, 0.5, 0.9}) {
    const glm::dvec3 c = center(t);
    EXPECT_NEAR(std::hypot(c.x, c.y), 10.0, 1e-6);
    EXPECT_NEAR(c.z, 2.0, 1e-6);
    const PathPose pose = arc->At(t);
    const glm::dvec3 forward = glm::conjugate(pose.cam_from_world.rotation) * glm::dvec3(0, 0, 1);
    EXPECT_NEAR(glm::dot(forward, glm::normalize(chosen.coverage.look_at - c)), 1.0, 1e-9);
  }
  // Smooth: consecutive frames of a 360-frame video move by similar small steps, slower at the
  // ends (cosine ease) than in the middle.
  const double middle_step = glm::length(center(0.25 + 1.0 / 360) - center(0.25));
  const double end_step = glm::length(center(1.0 / 360) - center(0.0));
  EXPECT_LT(end_step, 0.05 * middle_step);
  EXPECT_GT(middle_step, 0.0);
}

TEST(AutoPath, SurroundingCamerasGiveTheOrbit) {
  std::vector<double> ring;
  for (int a = 0; a < 360; a += 40) ring.push_back(a);
  const AutoPath chosen = MakeAutoPath(Cameras(ring, 8.0, 1.0), UnitBox());
  EXPECT_TRUE(chosen.coverage.surrounds);
  EXPECT_NE(dynamic_cast<const OrbitPath*>(chosen.path.get()), nullptr);
  EXPECT_NE(chosen.description.find("orbit"), std::string::npos);
}

}  // namespace
}  // namespace vdtm
