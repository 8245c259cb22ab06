#include "core/image.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace vdtm {

float SrgbToLinear(float v) {
  if (v <= 0.04045f) return v / 12.92f;
  return std::pow((v + 0.055f) / 1.055f, 2.4f);
}

float LinearToSrgb(float v) {
  if (v <= 0.0031308f) return 12.92f * v;
  return 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

const float* SrgbDecodeTable() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int c = 0; c < 256; ++c) t[c] = SrgbToLinear(static_cast<float>(c) / 255.0f);
    return t;
  }();
  return table.data();
}

namespace {

// Code c is chosen for linear values between the decoded values of c - 1 and c + 1, split at
// the midpoint of the codes' sRGB values (rounding in the encoded domain).
std::array<uint8_t, 65536> MakeEncodeTable() {
  std::array<uint8_t, 65536> t{};
  for (int i = 0; i < 65536; ++i) {
    const float encoded = LinearToSrgb(static_cast<float>(i) / 65535.0f) * 255.0f;
    t[i] = static_cast<uint8_t>(std::clamp(std::lround(encoded), 0L, 255L));
  }
  return t;
}

}  // namespace

const uint8_t* SrgbEncodeTable() {
  static const std::array<uint8_t, 65536> table = MakeEncodeTable();
  return table.data();
}

}  // namespace vdtm
