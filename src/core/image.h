// A float image, interleaved channels, row-major, row 0 at the top. Pixel (x, y) covers
// [x, x+1) x [y, y+1) in COLMAP's continuous pixel coordinates (centre at x + 0.5).
#pragma once

#include <cstddef>
#include <vector>

#include "core/error.h"

namespace vdtm {

struct FloatImage {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> data;

  FloatImage() = default;
  FloatImage(int w, int h, int c, float fill = 0.0f)
      : width(w), height(h), channels(c), data(static_cast<size_t>(w) * h * c, fill) {}

  bool empty() const { return data.empty(); }
  size_t Index(int x, int y, int c = 0) const {
    return (static_cast<size_t>(y) * width + x) * channels + c;
  }
  float& at(int x, int y, int c = 0) { return data[Index(x, y, c)]; }
  float at(int x, int y, int c = 0) const { return data[Index(x, y, c)]; }
  float* pixel(int x, int y) { return &data[Index(x, y)]; }
  const float* pixel(int x, int y) const { return &data[Index(x, y)]; }
};

// sRGB transfer functions (IEC 61966-2-1).
float SrgbToLinear(float v);
float LinearToSrgb(float v);

}  // namespace vdtm
