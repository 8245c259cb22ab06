#include "render/texels.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "core/image_cv.h"
#include "core/parallel_rows.h"
#include "render/source_view.h"

namespace vdtm {
namespace {

// A texel's linear colour and its alpha in the format's units (0..255 for 8 bits, 0..1 for half
// floats), and back from a mean alpha in those units.
inline glm::vec4 Decode(const Rgba8& t, const float* lut) {
  return glm::vec4(lut[t.r], lut[t.g], lut[t.b], static_cast<float>(t.a));
}
inline glm::vec4 Decode(const RgbaHalf& t, const float* /*lut*/) {
  return glm::vec4(imath_half_to_float(t.r), imath_half_to_float(t.g), imath_half_to_float(t.b),
                   imath_half_to_float(t.a));
}
inline void Encode(const glm::vec3& linear, float alpha, const uint8_t* encode, Rgba8* t) {
  *t = {EncodeSrgb8(linear.r, encode), EncodeSrgb8(linear.g, encode), EncodeSrgb8(linear.b, encode),
        static_cast<uint8_t>(std::lround(alpha))};
}
inline void Encode(const glm::vec3& linear, float alpha, const uint8_t* /*encode*/, RgbaHalf* t) {
  *t = {imath_float_to_half(linear.r), imath_float_to_half(linear.g), imath_float_to_half(linear.b),
        imath_float_to_half(alpha)};
}

// The 2x2 means of `fine` (fw x fh) into `coarse` (cw x ch): premultiplied in linear light,
// re-encoded.
template <class Texel>
void DownsampleTexels(const std::vector<Texel>& fine, int fw, int fh, int cw, int ch,
                      std::vector<Texel>* coarse) {
  coarse->resize(static_cast<size_t>(cw) * ch);
  const float* lut = SrgbDecodeTable();
  const uint8_t* encode = SrgbEncodeTable();
  ParallelRows(ch, [&](int y) {
    const int y0 = std::min(2 * y, fh - 1), y1 = std::min(2 * y + 1, fh - 1);
    for (int x = 0; x < cw; ++x) {
      const int x0 = std::min(2 * x, fw - 1), x1 = std::min(2 * x + 1, fw - 1);
      const Texel* taps[4] = {&fine[static_cast<size_t>(y0) * fw + x0], &fine[static_cast<size_t>(y0) * fw + x1],
                              &fine[static_cast<size_t>(y1) * fw + x0], &fine[static_cast<size_t>(y1) * fw + x1]};
      glm::vec3 sum(0.0f);
      float a = 0.0f;
      for (const Texel* t : taps) {
        const glm::vec4 d = Decode(*t, lut);
        sum += glm::vec3(d) * d.a;
        a += d.a;
      }
      Texel& out = (*coarse)[static_cast<size_t>(y) * cw + x];
      if (a > 0.0f) {
        Encode(sum * (1.0f / a), a * 0.25f, encode, &out);
      } else {
        out = Texel{};
      }
    }
  });
}

}  // namespace

void RemapToPinhole(const cv::Mat& src, const UndistortionMap& map, float scale, TexelLevel* level0) {
  const int w = map.pinhole.width, h = map.pinhole.height;
  const cv::Mat map_x = MatView(map.map_x, w, h);
  const cv::Mat map_y = MatView(map.map_y, w, h);
  cv::Mat dst;
  cv::remap(src, dst, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  const bool wide = level0->format == TexelFormat::kHalf;
  const uint8_t* encode = SrgbEncodeTable();
  ParallelRows(h, [&](int y) {
    const uint16_t* in = dst.ptr<uint16_t>(y);
    const size_t row = static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const uint16_t* q = in + 4 * x;
      constexpr float kInv = 1.0f / 65535.0f;
      const bool usable = q[3] >= 65470;
      if (wide) {
        const float s = scale * kInv;
        level0->wide[row + x] = {imath_float_to_half(q[0] * s), imath_float_to_half(q[1] * s),
                                 imath_float_to_half(q[2] * s), imath_float_to_half(usable ? 1.0f : 0.0f)};
      } else {
        level0->texels[row + x] = {EncodeSrgb8(q[0] * kInv, encode), EncodeSrgb8(q[1] * kInv, encode),
                                   EncodeSrgb8(q[2] * kInv, encode), static_cast<uint8_t>(usable ? 255 : 0)};
      }
    }
  });
}

TexelLevel Downsample(const TexelLevel& fine) {
  TexelLevel level;
  level.width = (fine.width + 1) / 2;
  level.height = (fine.height + 1) / 2;
  level.format = fine.format;
  if (fine.format == TexelFormat::kHalf) {
    DownsampleTexels(fine.wide, fine.width, fine.height, level.width, level.height, &level.wide);
  } else {
    DownsampleTexels(fine.texels, fine.width, fine.height, level.width, level.height, &level.texels);
  }
  return level;
}

}  // namespace vdtm
