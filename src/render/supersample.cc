#include "render/supersample.h"

#include <algorithm>
#include <cstdint>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace vdtm {

void BoxDownsample(const RenderResult& fine, int s, RenderResult* out) {
  VDTM_CHECK(s >= 1 && fine.color.channels == 4 && fine.color.width % s == 0 &&
             fine.color.height % s == 0);
  const int w = fine.color.width / s, h = fine.color.height / s;
  out->ClearLayers(w, h);
  const float inv_area = 1.0f / static_cast<float>(s * s);
  tbb::parallel_for(0, h, [&](int y) {
    int32_t tops[16];
    int votes[16];
    for (int x = 0; x < w; ++x) {
      float rgb[3] = {0.0f, 0.0f, 0.0f};
      float alpha = 0.0f, weight = 0.0f;
      int coloured = 0, filled = 0, holes = 0, distinct = 0;
      uint8_t contributors = 0;
      for (int dy = 0; dy < s; ++dy) {
        for (int dx = 0; dx < s; ++dx) {
          const size_t j = static_cast<size_t>(y * s + dy) * fine.color.width + (x * s + dx);
          const float* rgba = &fine.color.data[4 * j];
          for (int c = 0; c < 3; ++c) rgb[c] += rgba[3] * rgba[c];
          alpha += rgba[3];
          contributors = std::max(contributors, fine.contributors[j]);
          switch (fine.state[j]) {
            case PixelState::kColoured: {
              ++coloured;
              weight += fine.total_weight[j];
              const int32_t top = fine.top_source[j];
              int at = 0;
              while (at < distinct && tops[at] != top) ++at;
              if (at == distinct) {
                tops[distinct] = top;
                votes[distinct++] = 0;
              }
              ++votes[at];
              break;
            }
            case PixelState::kFilled: ++filled; break;
            case PixelState::kHole: ++holes; break;
            case PixelState::kEmpty: break;
          }
        }
      }
      const size_t i = static_cast<size_t>(y) * w + x;
      if (alpha > 0.0f) {
        for (int c = 0; c < 3; ++c) out->color.data[4 * i + c] = rgb[c] / alpha;
        out->color.data[4 * i + 3] = alpha * inv_area;
      }
      out->state[i] = coloured > 0 ? PixelState::kColoured
                      : filled > 0 ? PixelState::kFilled
                      : holes > 0  ? PixelState::kHole
                                   : PixelState::kEmpty;
      if (coloured > 0) {
        out->total_weight[i] = weight / static_cast<float>(coloured);
        int best = 0;
        for (int a = 1; a < distinct; ++a) {
          if (votes[a] > votes[best] || (votes[a] == votes[best] && tops[a] < tops[best])) best = a;
        }
        out->top_source[i] = tops[best];
      }
      out->contributors[i] = contributors;
    }
  });
}

FloatImage BoxDownsampleImage(const FloatImage& fine, int s) {
  VDTM_CHECK(s >= 1 && fine.width % s == 0 && fine.height % s == 0);
  const int w = fine.width / s, h = fine.height / s, channels = fine.channels;
  FloatImage out(w, h, channels);
  const float inv_area = 1.0f / static_cast<float>(s * s);
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < channels; ++c) {
        float sum = 0.0f;
        for (int dy = 0; dy < s; ++dy) {
          for (int dx = 0; dx < s; ++dx) sum += fine.at(x * s + dx, y * s + dy, c);
        }
        out.at(x, y, c) = sum * inv_area;
      }
    }
  });
  return out;
}

}  // namespace vdtm
