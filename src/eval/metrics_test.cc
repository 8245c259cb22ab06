#include "eval/metrics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace vdtm {
namespace {

FloatImage Noise(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  FloatImage image(w, h, 3);
  for (float& v : image.data) v = unit(rng);
  return image;
}

TEST(Metrics, IdenticalImagesScorePerfectly) {
  const FloatImage a = Noise(40, 30, 1);
  const ImageScore s = CompareImages(a, a);
  EXPECT_EQ(s.psnr, kMaxPsnr);
  EXPECT_NEAR(s.ssim, 1.0, 1e-6);
  EXPECT_EQ(s.coverage, 1.0);
  EXPECT_EQ(s.pixels, 1200u);
}

TEST(Metrics, PsnrOfAKnownError) {
  // Linear values whose sRGB encodings are exactly 0.5 and 0.6: MSE 0.01 -> 20 dB.
  FloatImage a(8, 8, 3, SrgbToLinear(0.5f)), b(8, 8, 3, SrgbToLinear(0.6f));
  EXPECT_NEAR(CompareImages(a, b).psnr, 20.0, 1e-4);
  EXPECT_NEAR(PsnrFromMse(1e-4), 40.0, 1e-12);
}

TEST(Metrics, SsimFallsWithStructureNotWithMaskedPixels) {
  const FloatImage truth = Noise(64, 48, 2);
  FloatImage damaged = truth;
  for (int y = 0; y < 48; ++y) {
    for (int x = 32; x < 64; ++x) {
      for (int c = 0; c < 3; ++c) damaged.at(x, y, c) = 0.0f;
    }
  }
  const ImageScore all = CompareImages(damaged, truth);
  EXPECT_LT(all.ssim, 0.6);
  EXPECT_LT(all.psnr, 15.0);
  // Scoring the left half only, away from the damage by more than the window, is exact again.
  FloatImage use(64, 48, 1, 0.0f);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 26; ++x) use.at(x, y) = 1.0f;
  }
  const ImageScore left = CompareImages(damaged, truth, &use);
  EXPECT_EQ(left.psnr, kMaxPsnr);
  EXPECT_NEAR(left.ssim, 1.0, 1e-6);
  EXPECT_NEAR(left.coverage, 26.0 / 64.0, 1e-12);
}

TEST(Metrics, NothingScoredIsReportedAsZeroCoverage) {
  const FloatImage a = Noise(4, 4, 3);
  const FloatImage none(4, 4, 1, 0.0f);
  const ImageScore s = CompareImages(a, a, &none);
  EXPECT_EQ(s.pixels, 0u);
  EXPECT_EQ(s.coverage, 0.0);
}

}  // namespace
}  // namespace vdtm
