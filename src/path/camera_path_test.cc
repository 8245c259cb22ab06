#include "path/camera_path.h"

#include <cmath>
#include <sstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/numbers.h"
#include "geometry/pinhole.h"

namespace vdtm {
namespace {


// A ring of cameras around `centre` in a tilted world (up = unit `up`), all looking at it.
Reconstruction Ring(const glm::dvec3& center, const glm::dvec3& up, double radius, double height, int n) {
  Reconstruction model;
  model.cameras.push_back(Camera{1, CameraModelId::kPinhole, 640, 480, {500, 500, 320, 240}});
  const glm::dvec3 u = glm::normalize(glm::cross(up, glm::dvec3(0.3, 0.2, 0.9)));
  const glm::dvec3 v = glm::cross(up, u);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * i / n;
    Image image;
    image.image_id = i + 1;
    image.camera_id = 1;
    image.name = "img_" + std::string(1, static_cast<char>('a' + i));
    const glm::dvec3 eye = center + height * up + radius * (std::cos(a) * u + std::sin(a) * v);
    image.cam_from_world = LookAt(eye, center, up);
    model.images.push_back(image);
  }
  model.RebuildIndex();
  return model;
}

TEST(CameraPath, OrbitRecoversTheRingOfPhotos) {
  const glm::dvec3 up = glm::normalize(glm::dvec3(0.2, -1.0, 0.3));
  const glm::dvec3 center(1e6, 2e6, -5e5);  // geo-registered
  const Reconstruction model = Ring(center, up, 12.0, 3.0, 16);
  BoundingBox box;
  box.Extend(center - glm::dvec3(5.0));
  box.Extend(center + glm::dvec3(5.0));
  const auto orbit = MakeOrbitPath(model, box);
  EXPECT_NEAR(glm::dot(orbit->up(), up), 1.0, 1e-9);
  EXPECT_LT(glm::length(orbit->look_at() - center), 1e-6);
  EXPECT_NEAR(orbit->radius(), 12.0, 1e-6);
  EXPECT_NEAR(orbit->height(), 3.0, 1e-6);
  // Frame 0 stands where the first photo (by name) stands.
  const PathPose first = orbit->Frame(0, 360);
  EXPECT_LT(glm::length(first.cam_from_world.Inverse().translation - model.images[0].CenterInWorld()), 1e-6);
  EXPECT_NEAR(first.vertical_fov_deg, 2.0 * std::atan(240.0 / 500.0) * 180.0 / kPi, 1e-9);
  // Closed: frame n would be frame 0 again, and every frame looks at the centre.
  for (int i = 0; i < 360; i += 37) {
    const Rigid3d pose = orbit->Frame(i, 360).cam_from_world;
    const glm::dvec3 in_cam = pose * center;
    EXPECT_NEAR(in_cam.x / in_cam.z, 0.0, 1e-9);
    EXPECT_NEAR(in_cam.y / in_cam.z, 0.0, 1e-9);
    EXPECT_GT(in_cam.z, 0.0);
  }
}

TEST(CameraPath, LookAtFallsBackWhenAxesAreParallel) {
  Reconstruction model;
  model.cameras.push_back(Camera{1, CameraModelId::kPinhole, 640, 480, {500, 500, 320, 240}});
  for (int i = 0; i < 5; ++i) {
    Image image;
    image.image_id = i + 1;
    image.camera_id = 1;
    image.name = std::to_string(i);
    image.cam_from_world.translation = glm::dvec3(-i, 0, 0);  // all looking along +z
    model.images.push_back(image);
  }
  BoundingBox box;
  box.Extend({0, 0, 10});
  box.Extend({4, 2, 12});
  EXPECT_EQ(EstimateLookAt(model, box), box.Center());
}

TEST(CameraPath, PhotosPathPassesThroughEveryPhoto) {
  const Reconstruction model = Ring({0, 0, 0}, {0, 0, 1}, 10.0, 2.0, 8);
  const auto path = MakePhotosPath(model);
  ASSERT_EQ(path->keyframes().size(), 8u);
  for (int i = 0; i < 8; ++i) {
    const PathPose pose = path->At(i / 7.0);
    const Rigid3d& truth = model.images[i].cam_from_world;
    EXPECT_LT(glm::length(pose.cam_from_world.Inverse().translation - model.images[i].CenterInWorld()), 1e-9);
    EXPECT_NEAR(std::abs(glm::dot(pose.cam_from_world.rotation, truth.rotation)), 1.0, 1e-9);
  }
  // Smooth: consecutive samples move by small, similar steps (no jumps at keyframes).
  double max_step = 0.0, min_step = 1e9;
  glm::dvec3 previous = path->At(0.0).cam_from_world.Inverse().translation;
  for (int i = 1; i <= 700; ++i) {
    const glm::dvec3 c = path->At(i / 700.0).cam_from_world.Inverse().translation;
    max_step = std::max(max_step, glm::length(c - previous));
    min_step = std::min(min_step, glm::length(c - previous));
    previous = c;
  }
  EXPECT_LT(max_step, 2.0 * min_step);
}

TEST(CameraPath, KeyframesFromJson) {
  std::istringstream in(R"({"up": [0, 0, 1], "keyframes": [
      {"time": 0, "position": [10, 0, 2], "look_at": [0, 0, 0], "fov": 40},
      {"time": 2, "position": [0, 10, 2], "look_at": [0, 0, 0], "fov": 60},
      {"time": 3, "position": [-10, 0, 2], "quaternion": [1, 0, 0, 0]}]})");
  const auto path = ReadKeyframesJson(in, "path.json", {0, 1, 0}, 55.0);
  ASSERT_EQ(path->keyframes().size(), 3u);
  EXPECT_NEAR(path->At(0.0).vertical_fov_deg, 40.0, 1e-12);
  EXPECT_NEAR(path->At(1.0 / 3.0).vertical_fov_deg, 50.0, 1e-9);
  EXPECT_NEAR(path->At(1.0).vertical_fov_deg, 55.0, 1e-12);
  const glm::dvec3 in_cam = path->At(0.0).cam_from_world * glm::dvec3(0.0);
  EXPECT_NEAR(in_cam.x, 0.0, 1e-9);
  EXPECT_GT(in_cam.z, 0.0);
}

std::string JsonError(const std::string& text) {
  std::istringstream in(text);
  try {
    ReadKeyframesJson(in, "path.json", {0, 0, 1}, 50.0);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CameraPath, BadJsonIsRefusedClearly) {
  EXPECT_EQ(JsonError(R"({"keyframes": [{"position": [0, 0, 0], "look_at": [1, 0, 0]}]})"),
            "path.json: a path needs at least 2 keyframes");
  EXPECT_EQ(JsonError(R"({"keyframes": [{"position": [0, 0], "look_at": [1, 0, 0]}]})"),
            "path.json: keyframe 0 \"position\" must be an array of 3 numbers");
  EXPECT_EQ(JsonError(R"({"keyframes": [{"position": [0, 0, 0]}, {"position": [1, 0, 0]}]})"),
            "path.json: keyframe 0 needs \"look_at\" or \"quaternion\"");
  EXPECT_EQ(JsonError(R"({"keyframes": [{"time": 1, "position": [0, 0, 0], "look_at": [1, 0, 0]},
                                        {"time": 1, "position": [1, 0, 0], "look_at": [2, 0, 0]}]})"),
            "path.json: keyframe 1 \"time\" must be greater than the previous keyframe's");
  EXPECT_EQ(JsonError("{\n\"keyframes\": [}"),
            "path.json:2: not valid JSON: syntax error while parsing value - unexpected '}'; "
            "expected '[', '{', or a literal");
}

}  // namespace
}  // namespace vdtm
