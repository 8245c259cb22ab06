// A float image, interleaved channels, row-major, row 0 at the top. Pixel (x, y) covers
// [x, x+1) x [y, y+1) in COLMAP's continuous pixel coordinates (centre at x + 0.5).
#pragma once

#include <cstddef>
#include <cstdint>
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

// An 8-bit image, interleaved channels, row-major, row 0 at the top (same pixel convention).
struct Image8 {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<uint8_t> data;

  Image8() = default;
  Image8(int w, int h, int c, uint8_t fill = 0)
      : width(w), height(h), channels(c), data(static_cast<size_t>(w) * h * c, fill) {}
  bool empty() const { return data.empty(); }
};

// Linear RGB as IEEE half floats (their bits), interleaved, row-major, row 0 at the top: a photo
// of more than 8 bits (16-bit files, EXR) in 6 bytes per pixel where FloatImage takes 12, its
// low bits and values above 1 kept.
struct HalfImage {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<uint16_t> data;

  HalfImage() = default;
  HalfImage(int w, int h, int c) : width(w), height(h), channels(c), data(static_cast<size_t>(w) * h * c, 0) {}
  bool empty() const { return data.empty(); }
};

// sRGB transfer functions (IEC 61966-2-1).
float SrgbToLinear(float v);
float LinearToSrgb(float v);

// An 8-bit texel: sRGB-encoded colour and a linear alpha (straight, not premultiplied).
struct Rgba8 {
  uint8_t r = 0, g = 0, b = 0, a = 0;
};

// A wide texel: linear colour and a linear alpha (straight), as IEEE half floats (their bits).
struct RgbaHalf {
  uint16_t r = 0, g = 0, b = 0, a = 0;
};

// The linear value of each 8-bit sRGB code, exactly SrgbToLinear(code / 255).
const float* SrgbDecodeTable();

// EncodeSrgb8's table: the code of each linear value i / 65535.
const uint8_t* SrgbEncodeTable();

// The nearest 8-bit sRGB code of a linear value (clamped to [0, 1]), through a 65536-entry
// table on the linear value: within 0.06 of a code of the exact encoding, and exact for the
// decoded value of every code (EncodeSrgb8(SrgbDecodeTable()[c]) == c). `table` is
// SrgbEncodeTable(), passed in by the loops that encode every pixel.
inline uint8_t EncodeSrgb8(float linear, const uint8_t* table) {
  const float clamped = linear > 0.0f ? (linear < 1.0f ? linear : 1.0f) : 0.0f;
  return table[static_cast<size_t>(clamped * 65535.0f + 0.5f)];
}
inline uint8_t EncodeSrgb8(float linear) { return EncodeSrgb8(linear, SrgbEncodeTable()); }

}  // namespace vdtm
