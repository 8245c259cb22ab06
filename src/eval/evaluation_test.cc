#include "eval/evaluation.h"

#include <gtest/gtest.h>

namespace vdtm {
namespace {

// A 32x32 view whose truth is a grey ramp, every pixel valid.
EvalView RampView() {
  EvalView view;
  view.name = "v.png";
  view.width = view.height = 32;
  view.truth = FloatImage(32, 32, 3);
  view.valid = FloatImage(32, 32, 1, 1.0f);
  for (int y = 0; y < 32; ++y) {
    for (int x = 0; x < 32; ++x) {
      for (int c = 0; c < 3; ++c) view.truth.at(x, y, c) = SrgbToLinear(0.2f + 0.02f * x);
    }
  }
  return view;
}

FloatImage RenderOf(const EvalView& view, int covered_columns) {
  FloatImage rgba(view.width, view.height, 4);
  for (int y = 0; y < view.height; ++y) {
    for (int x = 0; x < covered_columns; ++x) {
      for (int c = 0; c < 3; ++c) rgba.at(x, y, c) = view.truth.at(x, y, c);
      rgba.at(x, y, 3) = 1.0f;
    }
  }
  return rgba;
}

TEST(ScoreRender, EmptyPixelsCountAsBlackOverAllPixels) {
  const EvalView view = RampView();
  const ViewScore full = ScoreRender(RenderOf(view, 32), view);
  EXPECT_EQ(full.all.psnr, kMaxPsnr);
  EXPECT_EQ(full.covered.psnr, kMaxPsnr);
  EXPECT_DOUBLE_EQ(full.coverage, 1.0);

  const ViewScore half = ScoreRender(RenderOf(view, 16), view);
  EXPECT_DOUBLE_EQ(half.coverage, 0.5);
  EXPECT_EQ(half.covered.psnr, kMaxPsnr);  // what it drew is exact
  EXPECT_LT(half.all.psnr, 15.0);          // but the empty half is black against grey
  EXPECT_LT(half.all.ssim, full.all.ssim);
}

TEST(ScoreRender, InvalidTruthPixelsAreNotScored) {
  EvalView view = RampView();
  FloatImage rgba = RenderOf(view, 32);
  for (int y = 0; y < 32; ++y) {
    for (int x = 24; x < 32; ++x) {
      view.valid.at(x, y) = 0.0f;  // e.g. the tree in a masked photo
      for (int c = 0; c < 3; ++c) rgba.at(x, y, c) = 1.0f;
    }
  }
  const ViewScore score = ScoreRender(rgba, view);
  EXPECT_EQ(score.all.psnr, kMaxPsnr);
  EXPECT_DOUBLE_EQ(score.coverage, 1.0);
  EXPECT_EQ(score.all.pixels, 24u * 32u);
}

TEST(MeanScore, AveragesEveryField) {
  ViewScore a, b;
  a.all.psnr = 20.0;
  b.all.psnr = 30.0;
  a.covered.ssim = 0.5;
  b.covered.ssim = 0.7;
  a.coverage = 0.4;
  b.coverage = 0.6;
  a.render_ms = 10.0;
  b.render_ms = 30.0;
  const ViewScore mean = MeanScore({a, b});
  EXPECT_EQ(mean.name, "mean");
  EXPECT_DOUBLE_EQ(mean.all.psnr, 25.0);
  EXPECT_DOUBLE_EQ(mean.covered.ssim, 0.6);
  EXPECT_DOUBLE_EQ(mean.coverage, 0.5);
  EXPECT_DOUBLE_EQ(mean.render_ms, 20.0);
}

TEST(ComparisonImage, PutsRenderTruthAndErrorSideBySide) {
  const EvalView view = RampView();
  const FloatImage rgba = RenderOf(view, 16);
  const FloatImage image = ComparisonImage(rgba, view);
  EXPECT_EQ(image.width, 96);
  EXPECT_EQ(image.height, 32);
  EXPECT_FLOAT_EQ(image.at(40, 5, 0), view.truth.at(8, 5, 0));
  // No error: the ramp's black end; large error: bright.
  EXPECT_LT(image.at(64 + 8, 5, 0), 0.01f);
  EXPECT_GT(image.at(64 + 24, 5, 0), 0.5f);
}

}  // namespace
}  // namespace vdtm
