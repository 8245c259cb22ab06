#include "render/pull_push.h"

#include <cmath>

#include <gtest/gtest.h>

namespace vdtm {
namespace {

// A smooth colour field (a sky's gradient) with a square gap of `gap` pixels in the middle.
FloatImage GradientWithGap(int size, int gap) {
  FloatImage image(size, size, 4);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const bool hidden = std::abs(x - size / 2) < gap / 2 && std::abs(y - size / 2) < gap / 2;
      if (hidden) continue;
      image.at(x, y, 0) = 0.2f + 0.5f * y / size;
      image.at(x, y, 1) = 0.4f + 0.3f * x / size;
      image.at(x, y, 2) = 0.9f;
      image.at(x, y, 3) = 1.0f;
    }
  }
  return image;
}

TEST(PullPush, FillsAGapSmoothlyFromAroundItAndKeepsWhatWasSeen) {
  const FloatImage before = GradientWithGap(128, 40);
  FloatImage image = before;
  PullPushFill(&image, 1000.0);
  double worst = 0.0, largest_step = 0.0;
  for (int y = 0; y < 128; ++y) {
    for (int x = 0; x < 128; ++x) {
      ASSERT_EQ(image.at(x, y, 3), 1.0f);
      if (before.at(x, y, 3) == 1.0f) {
        for (int c = 0; c < 4; ++c) ASSERT_EQ(image.at(x, y, c), before.at(x, y, c));
        continue;
      }
      // The gradient the gap hides, and no streak: neighbours differ by little.
      worst = std::max(worst, std::abs(image.at(x, y, 0) - (0.2 + 0.5 * y / 128.0)));
      worst = std::max(worst, std::abs(image.at(x, y, 1) - (0.4 + 0.3 * x / 128.0)));
      worst = std::max(worst, std::abs(image.at(x, y, 2) - 0.9));
      if (x > 0) largest_step = std::max(largest_step, static_cast<double>(std::abs(image.at(x, y, 0) - image.at(x - 1, y, 0))));
      if (y > 0) largest_step = std::max(largest_step, static_cast<double>(std::abs(image.at(x, y, 0) - image.at(x, y - 1, 0))));
    }
  }
  // Measured: 0.0062 worst, 0.0044 largest step (the field's own step is 0.0039 a pixel).
  std::printf("pull-push in a 40 px gap: worst error %.4f, largest step between pixels %.4f\n", worst, largest_step);
  EXPECT_LT(worst, 0.06);
  EXPECT_LT(largest_step, 0.02);
}

TEST(PullPush, LeavesGapsDeeperThanTheLimitAndImagesWithNothingSeen) {
  FloatImage image = GradientWithGap(64, 40);
  PullPushFill(&image, 5.0);
  // The gap's centre is 20 px from the nearest seen pixel: beyond 5, it stays empty; its
  // border ring within 5 px is filled.
  EXPECT_EQ(image.at(32, 32, 3), 0.0f);
  EXPECT_EQ(image.at(32, 32, 0), 0.0f);
  EXPECT_EQ(image.at(32, 12 + 2, 3), 1.0f);
  FloatImage empty(16, 16, 4);
  PullPushFill(&empty, 100.0);
  for (float v : empty.data) EXPECT_EQ(v, 0.0f);
}

TEST(PullPush, AConstantColourFillsExactly) {
  FloatImage image(50, 30, 4);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 50; ++x) {
      if (x > 10 && x < 40) continue;
      image.at(x, y, 0) = 0.25f;
      image.at(x, y, 1) = 0.5f;
      image.at(x, y, 2) = 0.75f;
      image.at(x, y, 3) = 1.0f;
    }
  }
  PullPushFill(&image, 100.0);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 50; ++x) {
      EXPECT_NEAR(image.at(x, y, 0), 0.25f, 1e-6f);
      EXPECT_NEAR(image.at(x, y, 2), 0.75f, 1e-6f);
      EXPECT_EQ(image.at(x, y, 3), 1.0f);
    }
  }
}

}  // namespace
}  // namespace vdtm
