// UndistortionMap::Make checks the model's inverse at every pixel only where the map may fold:
// for every camera model, mild lenses and folding ones alike, the map must be the one checked
// at every pixel, bit for bit.
#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/camera_models.h"
#include "geometry/pinhole.h"
#include "render/renderer.h"
#include "render/source_view.h"
#include "testing/cameras.h"
#include "testing/meshes.h"

namespace vdtm {
namespace {

using testing::MakeCamera;

struct Case {
  const char* what;
  Camera camera;
  bool has_ghosts;  // the distortion folds inside the pinhole frame
};

std::vector<Case> Cases() {
  const double f = 36.0;
  return {
      {"SIMPLE_RADIAL k = -0.034 (lund_door's)", MakeCamera(CameraModelId::kSimpleRadial, {500, 160, 120, -0.034}, 320, 240), false},
      {"RADIAL", MakeCamera(CameraModelId::kRadial, {400, 160, 120, 0.05, -0.01}, 320, 240), false},
      {"OPENCV with tangential terms", MakeCamera(CameraModelId::kOpenCV, {420, 410, 158, 123, -0.12, 0.03, 0.001, -0.002}, 320, 240), false},
      {"FULL_OPENCV", MakeCamera(CameraModelId::kFullOpenCV, {400, 400, 160, 120, -0.1, 0.02, 0.001, 0.001, 0.0, 0.01, 0.0, 0.0}, 320, 240), false},
      {"OPENCV_FISHEYE at ~95 degrees", MakeCamera(CameraModelId::kOpenCVFisheye, {f, f, 48, 36, -0.02, 0.003, 0, 0}, 96, 72), false},
      {"FOV at ~95 degrees", MakeCamera(CameraModelId::kFOV, {f, f, 48, 36, 1.2}, 96, 72), false},
      {"OPENCV k1 = +0.5", MakeCamera(CameraModelId::kOpenCV, {60, 60, 48, 36, 0.5, 0, 0, 0}, 96, 72), false},
      {"OPENCV k1 = -0.5 (folds at r = 0.816)", MakeCamera(CameraModelId::kOpenCV, {60, 60, 48, 36, -0.5, 0, 0, 0}, 96, 72), true},
  };
}

size_t Dropped(const UndistortionMap& map) {
  size_t n = 0;
  for (float x : map.map_x) n += x < -1.0f;
  return n;
}

TEST(UndistortionMap, IsTheMapCheckedAtEveryPixelForEveryModel) {
  for (const Case& c : Cases()) {
    const UndistortionMap fast = UndistortionMap::Make(c.camera);
    const UndistortionMap full =
        UndistortionMap::Make(c.camera, UndistortionMap::InverseCheck::kEveryPixel);
    ASSERT_EQ(fast.map_x.size(), full.map_x.size()) << c.what;
    EXPECT_EQ(std::memcmp(fast.map_x.data(), full.map_x.data(), sizeof(float) * full.map_x.size()), 0) << c.what;
    EXPECT_EQ(std::memcmp(fast.map_y.data(), full.map_y.data(), sizeof(float) * full.map_y.size()), 0) << c.what;
    // The folding lens loses its ghosts; the others keep every pixel they project.
    if (c.has_ghosts) {
      EXPECT_GT(Dropped(full), full.map_x.size() / 20) << c.what;  // 580 of 6912
    }
  }
}

TEST(UndistortionMap, MildLensKeepsEveryPinholePixel) {
  const Camera camera = MakeCamera(CameraModelId::kSimpleRadial, {500, 160, 120, -0.034}, 320, 240);
  EXPECT_EQ(Dropped(UndistortionMap::Make(camera)), 0u);
}

// The renderer keeps a map per distinct distorted camera only while told to: a capture with a
// camera per photo must not keep one per photo (8 bytes per pixel each).
TEST(UndistortionMap, RendererKeepsTheMapsOfTheCamerasItIsToldTo) {
  Renderer renderer(testing::MakeBox({-1, -1, -1}, {1, 1, 1}), RenderOptions{});
  const Camera a = MakeCamera(CameraModelId::kSimpleRadial, {60, 32, 24, -0.03}, 64, 48);
  const Camera b = MakeCamera(CameraModelId::kSimpleRadial, {60, 32, 24, -0.05}, 64, 48);
  const Camera pinhole = MakeCamera(CameraModelId::kPinhole, {60, 60, 32, 24}, 64, 48);
  const Rigid3d pose = LookAt({0, 0, -4}, {0, 0, 0}, {0, -1, 0});
  Image8 photo(64, 48, 3);
  for (size_t i = 0; i < photo.data.size(); ++i) photo.data[i] = static_cast<uint8_t>(i * 7);
  const SourceView first = renderer.PrepareSource("a", a, pose, photo, {});
  EXPECT_EQ(renderer.undistortion_maps(), 1u);
  renderer.PrepareSource("b", b, pose, photo, {});
  renderer.PrepareSource("p", pinhole, pose, photo, {});  // a pinhole needs none
  renderer.PrepareSource("a again", a, pose, photo, {});  // made once per camera
  EXPECT_EQ(renderer.undistortion_maps(), 2u);
  renderer.RetainUndistortionMaps({&b});
  EXPECT_EQ(renderer.undistortion_maps(), 1u);
  renderer.RetainUndistortionMaps({});
  EXPECT_EQ(renderer.undistortion_maps(), 0u);
  // Made again, the map prepares the same source.
  const SourceView again = renderer.PrepareSource("a", a, pose, photo, {});
  ASSERT_EQ(again.color[0].texels.size(), first.color[0].texels.size());
  EXPECT_EQ(std::memcmp(again.color[0].texels.data(), first.color[0].texels.data(),
                        sizeof(Rgba8) * first.color[0].texels.size()),
            0);
}

}  // namespace
}  // namespace vdtm
