// SampleForFootprint (compositor.h) skips the footprint where its bound at cos_r = 1 is below
// SingleLevelFootprint: the shortcut must give SampleFiltered's sample bit for bit.
#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "render/compositor.h"
#include "render/source_view.h"
#include "render/texels.h"

namespace vdtm {
namespace {

// A source of `w` x `h` random 8-bit texels (alpha too: masks and feathers) with its full
// pyramid, as SampleFiltered reads it.
SourceView RandomSource(int w, int h, uint32_t seed) {
  SourceView view;
  view.camera.intrinsics.width = w;
  view.camera.intrinsics.height = h;
  TexelLevel level0;
  level0.width = w;
  level0.height = h;
  level0.texels.resize(static_cast<size_t>(w) * h);
  std::mt19937 rng(seed);
  for (Rgba8& t : level0.texels) {
    t.r = static_cast<uint8_t>(rng());
    t.g = static_cast<uint8_t>(rng());
    t.b = static_cast<uint8_t>(rng());
    t.a = static_cast<uint8_t>(rng() % 4 == 0 ? rng() : 255);
  }
  view.color.push_back(std::move(level0));
  while (view.color.back().width > 1 || view.color.back().height > 1) {
    view.color.push_back(Downsample(view.color.back()));
  }
  return view;
}

bool SameBits(const glm::vec4& a, const glm::vec4& b) { return std::memcmp(&a, &b, sizeof(a)) == 0; }

TEST(SampleForFootprint, GivesSampleFilteredAtSourceFootprintBitForBit) {
  const SourceView view = RandomSource(96, 64, 7);
  const float* lut = SrgbDecodeTable();
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  int shortcut = 0, full = 0;
  for (int first_level = 0; first_level < 4; ++first_level) {
    Candidate c;
    c.view = &view;
    c.first_level = first_level;
    c.focal = 80.0f;
    for (int i = 0; i < 20000; ++i) {
      const float u = unit(rng) * view.width(), v = unit(rng) * view.height();
      const float z = 0.5f + 20.0f * unit(rng);
      // Surface seen by the output pixel at cos_v, by the source at cos_r (d2 = |d|^2).
      const float cos_v = std::max(1e-3f, unit(rng));
      const float d2 = 0.25f + 50.0f * unit(rng);
      const float n_dot_d = (unit(rng) < 0.5f ? -1.0f : 1.0f) * unit(rng) * std::sqrt(d2);
      const float pixel_footprint = 3.0f * unit(rng) * z / c.focal * (1 << first_level);
      const float bound = std::min(1.0f / cos_v, kMaxFootprintCosRatio);
      const float cos_r = std::abs(n_dot_d) / std::sqrt(d2);
      const float footprint = SourceFootprint(pixel_footprint, c.focal, z, cos_r, cos_v);
      const glm::vec4 expected = SampleFiltered(view, first_level, u, v, footprint, lut);
      const glm::vec4 got = SampleForFootprint(c, u, v, z, n_dot_d, d2, pixel_footprint, cos_v,
                                               bound, lut);
      ASSERT_TRUE(SameBits(expected, got))
          << "first level " << first_level << " footprint " << footprint << " at (" << u << ", "
          << v << ")";
      (pixel_footprint * c.focal * bound < SingleLevelFootprint(first_level) * z ? shortcut
                                                                                 : full)++;
    }
  }
  // Both ways were taken, often.
  EXPECT_GT(shortcut, 10000);
  EXPECT_GT(full, 10000);
}

TEST(SampleForFootprint, SingleLevelBoundIsWhereSampleFilteredStartsBlendingTheNextLevel) {
  // Just below the bound SampleFiltered reads the first level alone; 1 % above sqrt(2) 2^l it
  // blends in the next, so the bound is not needlessly low.
  const SourceView view = RandomSource(64, 64, 3);
  const float* lut = SrgbDecodeTable();
  for (int first_level = 0; first_level < 3; ++first_level) {
    const float below = SingleLevelFootprint(first_level);
    const float above = 1.01f * 1.41421356f * static_cast<float>(1 << first_level);
    int differing = 0;
    for (float u = 0.5f; u < 64.0f; u += 3.7f) {
      for (float v = 0.5f; v < 64.0f; v += 3.1f) {
        const glm::vec4 single = SampleSingleLevel(view, first_level, u, v, lut);
        EXPECT_TRUE(SameBits(SampleFiltered(view, first_level, u, v, below, lut), single));
        differing += !SameBits(SampleFiltered(view, first_level, u, v, above, lut), single);
      }
    }
    EXPECT_GT(differing, 200) << "first level " << first_level;
  }
}

}  // namespace
}  // namespace vdtm
