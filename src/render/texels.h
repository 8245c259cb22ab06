// A source's colour levels (source_view.h): their two storage formats, bilinear sampling of
// either, and the steps that make them (level 0 resampled from a distorted photo, the coarser
// levels of the mip pyramid).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Imath/half.h>
#include <glm/glm.hpp>
#include <opencv2/core.hpp>

#include "core/image.h"

namespace vdtm {

struct UndistortionMap;

// How a source's colour is stored: 8-bit sRGB (photos of 8 bits: JPEG, most PNG and TIFF) or
// linear half floats (photos of more bits: 16-bit files, EXR), feather in alpha either way.
enum class TexelFormat : uint8_t { kSrgb8 = 0, kHalf = 1 };
inline size_t TexelBytes(TexelFormat format) {
  return format == TexelFormat::kHalf ? sizeof(RgbaHalf) : sizeof(Rgba8);
}

// One level of a source's colour pyramid, in its format: `texels` (kSrgb8, feather in alpha) or
// `wide` (kHalf). Prepared in this process or mapped from the cache (`mapped`, `mapped_wide`);
// neither when the level is not resident.
struct TexelLevel {
  int width = 0, height = 0;
  TexelFormat format = TexelFormat::kSrgb8;
  std::vector<Rgba8> texels;
  std::vector<RgbaHalf> wide;
  const Rgba8* mapped = nullptr;
  const RgbaHalf* mapped_wide = nullptr;

  const Rgba8* data() const { return mapped != nullptr ? mapped : texels.data(); }
  const RgbaHalf* data_wide() const { return mapped_wide != nullptr ? mapped_wide : wide.data(); }
  // The level's bytes as stored (either format).
  const void* bytes() const {
    return format == TexelFormat::kHalf ? static_cast<const void*>(data_wide())
                                        : static_cast<const void*>(data());
  }
  size_t byte_count() const { return TexelBytes(format) * static_cast<size_t>(width) * height; }
  bool resident() const {
    return mapped != nullptr || mapped_wide != nullptr || !texels.empty() || !wide.empty();
  }
  bool on_heap() const { return !texels.empty() || !wide.empty(); }
  void Release() {
    std::vector<Rgba8>().swap(texels);
    std::vector<RgbaHalf>().swap(wide);
    mapped = nullptr;
    mapped_wide = nullptr;
  }
};

// Resamples a photo given as linear 16-bit RGB + validity (CV_16UC4, validity 65535 or 0; the
// colour is linear / `scale`) through `map` onto the pinhole grid of `level0` (sized, its
// format set): colour in 8-bit sRGB or half floats, alpha 1 where every tap blended was usable.
void RemapToPinhole(const cv::Mat& src, const UndistortionMap& map, float scale, TexelLevel* level0);

// The next coarser colour level, in the same format: premultiplied 2x2 means in linear light
// (sizes round up, the last row/column repeated), re-encoded.
TexelLevel Downsample(const TexelLevel& fine);

// One bilinear tap: the texel's linear colour premultiplied by its alpha, times `weight`.
inline glm::vec4 Tap(const Rgba8& t, float weight, const float* lut) {
  const float a = weight * (1.0f / 255.0f) * static_cast<float>(t.a);
  return glm::vec4(lut[t.r] * a, lut[t.g] * a, lut[t.b] * a, a);
}
inline glm::vec4 Tap(const RgbaHalf& t, float weight, const float* /*lut*/) {
  const float a = weight * imath_half_to_float(t.a);
  return glm::vec4(imath_half_to_float(t.r) * a, imath_half_to_float(t.g) * a,
                   imath_half_to_float(t.b) * a, a);
}

// floor(x) as an int, for texel coordinates (|x| < 2^31): the truncation, one less below it.
// The same value as std::floor, which without SSE4.1 is a call per tap.
inline int FloorToInt(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i) ? 1 : 0);
}

// Bilinear sample of `texels` (w x h) at (u, v), as SampleLevel.
template <class Texel>
inline glm::vec4 SampleTexels(const Texel* texels, int w, int h, float u, float v, const float* lut) {
  const float x = u - 0.5f, y = v - 0.5f;
  int x0 = FloorToInt(x), y0 = FloorToInt(y);
  const float ax = x - static_cast<float>(x0), ay = y - static_cast<float>(y0);
  int x1 = x0 + 1, y1 = y0 + 1;
  x0 = x0 < 0 ? 0 : (x0 >= w ? w - 1 : x0);
  x1 = x1 < 0 ? 0 : (x1 >= w ? w - 1 : x1);
  y0 = y0 < 0 ? 0 : (y0 >= h ? h - 1 : y0);
  y1 = y1 < 0 ? 0 : (y1 >= h ? h - 1 : y1);
  const Texel* row0 = texels + static_cast<size_t>(y0) * w;
  const Texel* row1 = texels + static_cast<size_t>(y1) * w;
  return Tap(row0[x0], (1.0f - ax) * (1.0f - ay), lut) + Tap(row0[x1], ax * (1.0f - ay), lut) +
         Tap(row1[x0], (1.0f - ax) * ay, lut) + Tap(row1[x1], ax * ay, lut);
}

// Bilinear sample of a colour level at continuous pixel coordinates (u, v) of that level (pixel
// centres at +0.5), clamped to the edge: linear RGB premultiplied by the feather, and the
// feather. Each tap is linearised (the sRGB table, or the half floats) and premultiplied before
// the taps are blended, so a masked texel's colour never leaks into a sample.
// `lut` is SrgbDecodeTable(), passed in by loops that sample many times. Always inlined: the
// inner loops call it once per sample, and GCC otherwise leaves it a call in some of them.
[[gnu::always_inline]] inline glm::vec4 SampleLevel(const TexelLevel& level, float u, float v,
                             const float* lut = SrgbDecodeTable()) {
  if (level.format == TexelFormat::kHalf) {
    return SampleTexels(level.data_wide(), level.width, level.height, u, v, lut);
  }
  return SampleTexels(level.data(), level.width, level.height, u, v, lut);
}

}  // namespace vdtm
