#include "render/environment.h"

#include <cmath>

#include <gtest/gtest.h>

#include "render/render_test_util.h"
#include "render/renderer.h"

namespace vdtm {
namespace {

// The flat-colour wall (render_test_util.h) with 5 photos 1.5 apart: above and below the wall
// each sees the environment.
struct Scene : testing::FlatWall {
  Scene() : FlatWall(5, 1.5, [](int i) { return glm::vec3(0.1f + 0.2f * i, 0.8f - 0.15f * i, 0.4f); }) {}
  Renderer MakeRenderer() const {
    RenderOptions options;
    options.environment = true;
    return FlatWall::MakeRenderer(options);
  }
};

TEST(Environment, AtAPhotosCameraTheBackgroundIsThatPhoto) {
  const Scene scene;
  const Renderer renderer = scene.MakeRenderer();
  const RenderResult r = renderer.Render(IdealPinholeOf(scene.camera), scene.poses[2]);
  ASSERT_EQ(r.environment.width, 160);
  // Rows above the wall (it spans rows 10..110 seen from 6 away): empty of proxy, and the
  // environment there is photo 2's colour (its own view dominates, as on the surface).
  int checked = 0;
  for (int y = 2; y < 8; ++y) {
    for (int x = 4; x < 156; ++x) {
      const size_t i = static_cast<size_t>(y) * 160 + x;
      ASSERT_EQ(r.state[i], PixelState::kEmpty);
      ASSERT_EQ(r.environment.data[4 * i + 3], 1.0f) << x << "," << y;
      for (int c = 0; c < 3; ++c) {
        // The photo as stored: 8-bit sRGB.
        const float stored = SrgbToLinear(std::round(LinearToSrgb(scene.colours[2][c]) * 255.0f) / 255.0f);
        // (Premultiplied 8-bit texels in the feather ramp: +-0.001.)
        EXPECT_NEAR(r.environment.data[4 * i + c], stored, 1e-3f);
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Environment, ANovelViewBlendsTheNearestPhotosAndLeavesUnseenDirectionsEmpty) {
  const Scene scene;
  const Renderer renderer = scene.MakeRenderer();
  PinholeIntrinsics k = IdealPinholeOf(scene.camera);
  // Between photos 2 and 3, a little farther back: the background above the wall mixes their
  // colours; far to the side and up, where no photo looks, it stays empty (alpha 0, black).
  const RenderResult r = renderer.Render(k, LookAt({0.75, 0, -7}, {0.75, 0, 0}, {0, -1, 0}));
  const size_t above = static_cast<size_t>(3) * 160 + 80;
  ASSERT_EQ(r.state[above], PixelState::kEmpty);
  ASSERT_EQ(r.environment.data[4 * above + 3], 1.0f);
  const glm::vec3 c(r.environment.data[4 * above], r.environment.data[4 * above + 1], r.environment.data[4 * above + 2]);
  // Within the segment of photo 2's and photo 3's colours (the two nearest share the weight).
  const glm::vec3 a = scene.colours[2], b = scene.colours[3];
  const float t = glm::dot(c - a, b - a) / glm::dot(b - a, b - a);
  EXPECT_GT(t, 0.2f);
  EXPECT_LT(t, 0.8f);
  EXPECT_LT(glm::length(c - (a + t * (b - a))), 0.05f);
  const RenderResult away = renderer.Render(k, LookAt({0, 0, -7}, {0, -20, -7}, {0, 0, 1}));
  for (size_t i = 0; i < away.state.size(); ++i) {
    if (away.state[i] == PixelState::kEmpty) {
      EXPECT_EQ(away.environment.data[4 * i + 3], 0.0f);
    }
  }
}

TEST(Background, ParsesEveryKindAndNamesWhatIsWrong) {
  Background b;
  std::string why;
  ASSERT_TRUE(ParseBackground("environment", &b, &why));
  EXPECT_EQ(b.kind, Background::Kind::kEnvironment);
  ASSERT_TRUE(ParseBackground("#ff8000", &b, &why));
  EXPECT_EQ(b.kind, Background::Kind::kColour);
  EXPECT_FLOAT_EQ(b.colour.r, 1.0f);
  EXPECT_NEAR(b.colour.g, SrgbToLinear(128.0f / 255.0f), 1e-6f);
  EXPECT_FLOAT_EQ(b.colour.b, 0.0f);
  EXPECT_FALSE(ParseBackground("#ff80", &b, &why));
  EXPECT_EQ(why, "expected environment, black, transparent or #RRGGBB, got '#ff80'");
}

TEST(Background, OverBackgroundKeepsTheProxyAndFillsBehindIt) {
  FloatImage rgba(2, 1, 4);
  rgba.data = {0.5f, 0.5f, 0.5f, 1.0f, 0.0f, 0.0f, 0.0f, 0.0f};  // covered, empty
  FloatImage environment(2, 1, 4);
  environment.data = {0.9f, 0.9f, 0.9f, 1.0f, 0.2f, 0.4f, 0.6f, 1.0f};
  Background env;
  env.kind = Background::Kind::kEnvironment;
  const FloatImage out = OverBackground(rgba, env, environment);
  ASSERT_EQ(out.channels, 3);
  EXPECT_EQ(out.data, (std::vector<float>{0.5f, 0.5f, 0.5f, 0.2f, 0.4f, 0.6f}));
  Background transparent;
  EXPECT_EQ(OverBackground(rgba, transparent, environment).data, rgba.data);
}

}  // namespace
}  // namespace vdtm
