// The blend's weights are continuous in the view and across every edge of a photo's support
// (frame edges, masks), and a masked photo leaves its blend slot to the next best one.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "render/render_test_util.h"
#include "render/renderer.h"

namespace vdtm {
namespace {

// The flat-colour wall (render_test_util.h) with 7 photos 1 apart: a jump in the weights is a
// jump in colour. Photo 3 (the middle) is masked on its left half.
struct Wall : testing::FlatWall {
  std::vector<FloatImage> validity;
  Wall()
      : FlatWall(7, 1.0, [](int i) {
          return glm::vec3(0.15f + 0.12f * i, 0.85f - 0.11f * i, 0.3f + 0.2f * (i % 3));
        }) {
    for (int i = 0; i < 7; ++i) {
      FloatImage valid(160, 120, 1, 1.0f);
      if (i == 3) {
        for (int y = 0; y < 120; ++y) {
          for (int xp = 0; xp < 80; ++xp) valid.at(xp, y, 0) = 0.0f;
        }
      }
      validity.push_back(valid);
    }
  }
  Renderer MakeRenderer(const RenderOptions& options) const { return FlatWall::MakeRenderer(options, validity); }
};

PinholeIntrinsics VirtualCamera() {
  PinholeIntrinsics k;
  k.width = 200;
  k.height = 100;
  k.fx = k.fy = 90.0;
  k.cx = 100.0;
  k.cy = 50.0;
  return k;
}

// The largest change of any pixel's colour between consecutive views of a sweep of the virtual
// camera along x from -0.3 to 0.3, above the photos (so no view lines up with a photo's, where
// ULR's 1 / D peaks), in `steps`, over the pixels away from the wall's outline (the proxy's
// silhouette in every photo, where the depth maps' visibility is a per-texel test).
double LargestStepChange(const Renderer& renderer, int steps) {
  const PinholeIntrinsics k = VirtualCamera();
  RenderResult previous;
  double largest = 0.0;
  for (int s = 0; s <= steps; ++s) {
    const double x = -0.3 + 0.6 * s / steps;
    const RenderResult r = renderer.Render(k, LookAt({x, -2.0, -9}, {x, 0, 0}, {0, -1, 0}));
    if (s > 0) largest = std::max(largest, testing::LargestColourChange(r, previous, 3.5f, 1.5f));
    previous = r;
  }
  return largest;
}

TEST(BlendContinuity, ChangeBetweenViewsShrinksWithTheStep) {
  const Wall wall;
  RenderOptions options;
  options.fill_holes = false;
  const Renderer renderer = wall.MakeRenderer(options);
  const double coarse = LargestStepChange(renderer, 12);
  const double fine = LargestStepChange(renderer, 96);
  // Continuous weights: an eighth of the step, about an eighth of the change (measured: 0.0755
  // -> 0.0178). A jump does not shrink: ranking by fitness alone, with the feather applied after
  // it, gave 0.0997 (12 steps) -> 0.096 (768 steps), at photo 3's mask edge and the frame edges
  // of photos 0 and 6.
  std::printf("largest change between views: %.4f (12 steps), %.4f (96 steps)\n", coarse, fine);
  EXPECT_GT(coarse, 0.0);
  EXPECT_LT(fine, 0.4 * coarse) << "coarse " << coarse << ", fine " << fine;
}

TEST(BlendContinuity, MaskedBestPhotoLeavesItsSlotToTheNext) {
  // The view from photo 3's own centre: photo 3 is the best everywhere it sees, and masked on
  // the left half of its frame. With k = 1 and no hole filling, the next best photo serves there.
  const Wall wall;
  for (const int k : {1, 4}) {
    RenderOptions options;
    options.k = k;
    options.fill_holes = false;
    const Renderer renderer = wall.MakeRenderer(options);
    const PinholeIntrinsics view = IdealPinholeOf(wall.camera);
    const RenderResult r = renderer.Render(view, LookAt({0.0, -0.05, -6.2}, {0, 0, 0}, {0, -1, 0}));
    size_t proxy = 0, holes = 0;
    for (PixelState s : r.state) {
      proxy += s != PixelState::kEmpty;
      holes += s == PixelState::kHole;
    }
    EXPECT_GT(proxy, 0u);
    EXPECT_EQ(holes, 0u) << "k = " << k << ": " << holes << " of " << proxy << " proxy pixels are holes";
  }
}

}  // namespace
}  // namespace vdtm
