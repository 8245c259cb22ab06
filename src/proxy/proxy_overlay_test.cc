#include "proxy/proxy_overlay.h"

#include <gtest/gtest.h>

namespace vdtm {
namespace {

TEST(OverlayProxy, TintsWhatThePrimitiveCoversAndLeavesTheRest) {
  Camera camera;
  camera.model = CameraModelId::kPinhole;
  camera.width = 64;
  camera.height = 48;
  camera.params = {50.0, 50.0, 32.0, 24.0};
  // A 2 x 2 square 5 units in front of an identity camera, covering the middle of the image.
  ProxyPrimitive square;
  square.rect.center = {0, 0, 5};
  square.rect.u = {1, 0, 0};
  square.rect.v = {0, -1, 0};  // front (u × v = -z) towards the camera
  square.rect.half_size = {1, 1};
  const FloatImage photo(64, 48, 3, 0.5f);
  const FloatImage out = OverlayProxy(photo, camera, Rigid3d{}, {square});
  ASSERT_EQ(out.width, 64);
  // The centre is tinted (red for the first primitive), a corner is the photograph.
  EXPECT_NE(out.at(32, 24, 1), 0.5f);
  EXPECT_GT(out.at(32, 24, 0), out.at(32, 24, 1));
  for (int c = 0; c < 3; ++c) EXPECT_EQ(out.at(1, 1, c), 0.5f);
  // The square spans 50 * 2 / 5 = 20 pixels: the outline lies near x = 32 +- 10.
  EXPECT_EQ(out.at(22, 24, 0), 1.0f);
  EXPECT_EQ(out.at(12, 24, 0), 0.5f);
}

}  // namespace
}  // namespace vdtm
