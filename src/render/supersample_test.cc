#include "render/supersample.h"

#include <gtest/gtest.h>

#include "render/render_test_util.h"
#include "render/renderer.h"

namespace vdtm {
namespace {

using testing::BoxScene;
using testing::RingOfCameras;

TEST(Supersample, FlatInteriorMatchesOneSampleAndSilhouettesGetFractionalAlpha) {
  // Uniformly grey photos: inside the surface every subsample has the same colour, so the box
  // filter must return it; at the silhouette alpha is the covered fraction.
  BoxScene scene;
  for (FloatImage& photo : scene.photos) photo = FloatImage(photo.width, photo.height, 3, 0.4f);
  RenderOptions one, two;
  two.supersample = 2;
  const Rigid3d pose = RingOfCameras(1, 4.5, -1.0, 0.21)[0];
  const RenderResult a = scene.MakeRenderer(one).Render(scene.k, pose);
  const RenderResult b = scene.MakeRenderer(two).Render(scene.k, pose);
  ASSERT_EQ(b.color.width, scene.k.width);
  ASSERT_EQ(b.color.height, scene.k.height);
  ASSERT_EQ(b.gbuffer.width, scene.k.width);
  int interior = 0, fractional_one = 0, fractional_two = 0;
  for (int y = 1; y + 1 < scene.k.height; ++y) {
    for (int x = 1; x + 1 < scene.k.width; ++x) {
      const float alpha_a = a.color.at(x, y, 3), alpha_b = b.color.at(x, y, 3);
      fractional_one += alpha_a > 0.0f && alpha_a < 1.0f;
      fractional_two += alpha_b > 0.0f && alpha_b < 1.0f;
      bool inside = true;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) inside &= a.color.at(x + dx, y + dy, 3) == 1.0f;
      }
      if (!inside) continue;
      ++interior;
      EXPECT_FLOAT_EQ(alpha_b, 1.0f);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(b.color.at(x, y, c), a.color.at(x, y, c), 1e-5f);
    }
  }
  EXPECT_GT(interior, 1000);
  EXPECT_EQ(fractional_one, 0);
  EXPECT_GT(fractional_two, 50);
}

TEST(Supersample, BoxFilterIsAlphaAware) {
  RenderResult fine;
  fine.color = FloatImage(2, 2, 4, 0.0f);
  fine.state.assign(4, PixelState::kColoured);
  fine.total_weight = {1.0f, 2.0f, 3.0f, 0.0f};
  fine.top_source = {7, 3, 7, -1};
  fine.contributors = {2, 4, 1, 0};
  const float colours[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < 3; ++c) fine.color.data[4 * i + c] = colours[i][c];
    fine.color.data[4 * i + 3] = 1.0f;
  }
  fine.state[3] = PixelState::kEmpty;
  RenderResult out;
  BoxDownsample(fine, 2, &out);
  ASSERT_EQ(out.color.width, 1);
  EXPECT_FLOAT_EQ(out.color.data[3], 0.75f);
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(out.color.data[c], 1.0f / 3.0f);
  EXPECT_EQ(out.state[0], PixelState::kColoured);
  EXPECT_FLOAT_EQ(out.total_weight[0], 2.0f);
  EXPECT_EQ(out.top_source[0], 7);
  EXPECT_EQ(out.contributors[0], 4);
}

TEST(Supersample, EveryWeightModeCombinesWithIt) {
  // At a source camera every weighting returns the photo, so the supersampled frames agree.
  const BoxScene scene;
  RenderOptions exact;
  exact.supersample = 2;
  const RenderResult reference = scene.MakeRenderer(exact).Render(scene.k, scene.poses[0]);
  for (WeightMode mode : {WeightMode::kVertex, WeightMode::kFace, WeightMode::kSubdivided}) {
    RenderOptions options = exact;
    options.weights = mode;
    const RenderResult r = scene.MakeRenderer(options).Render(scene.k, scene.poses[0]);
    EXPECT_GE(testing::PsnrSrgb(r.color, reference.color, [&](int x, int y) {
                return reference.color.at(x, y, 3) > 0.0f;
              }),
              45.0);
    EXPECT_EQ(r.state, reference.state);
  }
}

}  // namespace
}  // namespace vdtm
