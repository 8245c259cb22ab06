#include "render/pull_push.h"

#include <algorithm>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace vdtm {
namespace {

// One pyramid level: premultiplied colour and coverage, both the mean over its footprint.
struct Level {
  int width = 0, height = 0;
  std::vector<float> rgba;  // 4 per pixel
};

Level Pull(const Level& fine) {
  Level coarse;
  coarse.width = (fine.width + 1) / 2;
  coarse.height = (fine.height + 1) / 2;
  coarse.rgba.assign(static_cast<size_t>(coarse.width) * coarse.height * 4, 0.0f);
  for (int y = 0; y < coarse.height; ++y) {
    for (int x = 0; x < coarse.width; ++x) {
      float sum[4] = {0.0f, 0.0f, 0.0f, 0.0f};
      int count = 0;
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const int fx = 2 * x + dx, fy = 2 * y + dy;
          if (fx >= fine.width || fy >= fine.height) continue;
          const float* p = &fine.rgba[(static_cast<size_t>(fy) * fine.width + fx) * 4];
          for (int c = 0; c < 4; ++c) sum[c] += p[c];
          ++count;
        }
      }
      float* q = &coarse.rgba[(static_cast<size_t>(y) * coarse.width + x) * 4];
      for (int c = 0; c < 4; ++c) q[c] = sum[c] / count;
    }
  }
  return coarse;
}

// The coarse level's filled colour (opaque after its own push) at the fine pixel (x, y),
// bilinearly: fine pixel centres lie at (x + 0.5) / 2 - 0.5 in coarse pixels.
void Interpolate(const Level& coarse, int x, int y, float out[3]) {
  const float cx = std::clamp((x + 0.5f) * 0.5f - 0.5f, 0.0f, static_cast<float>(coarse.width - 1));
  const float cy = std::clamp((y + 0.5f) * 0.5f - 0.5f, 0.0f, static_cast<float>(coarse.height - 1));
  const int x0 = static_cast<int>(cx), y0 = static_cast<int>(cy);
  const int x1 = std::min(x0 + 1, coarse.width - 1), y1 = std::min(y0 + 1, coarse.height - 1);
  const float tx = cx - x0, ty = cy - y0;
  const auto at = [&](int px, int py, int c) {
    return coarse.rgba[(static_cast<size_t>(py) * coarse.width + px) * 4 + c];
  };
  for (int c = 0; c < 3; ++c) {
    out[c] = (1 - ty) * ((1 - tx) * at(x0, y0, c) + tx * at(x1, y0, c)) +
             ty * ((1 - tx) * at(x0, y1, c) + tx * at(x1, y1, c));
  }
}

// Makes every pixel of `fine` opaque: its colour plus (1 - alpha) times the coarse estimate.
void Push(const Level& coarse, Level* fine) {
  for (int y = 0; y < fine->height; ++y) {
    for (int x = 0; x < fine->width; ++x) {
      float* p = &fine->rgba[(static_cast<size_t>(y) * fine->width + x) * 4];
      const float missing = std::max(0.0f, 1.0f - p[3]);
      if (missing > 0.0f) {
        float estimate[3];
        Interpolate(coarse, x, y, estimate);
        for (int c = 0; c < 3; ++c) p[c] += missing * estimate[c];
      }
      p[3] = 1.0f;
    }
  }
}

}  // namespace

void PullPushFill(FloatImage* rgba, double max_depth) {
  VDTM_CHECK(rgba->channels == 4);
  const int w = rgba->width, h = rgba->height;
  if (w == 0 || h == 0) return;
  // Which pixels to fill: the uncovered ones within max_depth of a covered one.
  cv::Mat gaps(h, w, CV_8U);
  bool any_gap = false, any_seen = false;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool seen = rgba->at(x, y, 3) > 0.0f;
      gaps.at<uint8_t>(y, x) = seen ? 0 : 255;
      any_gap |= !seen;
      any_seen |= seen;
    }
  }
  if (!any_gap || !any_seen) return;
  cv::Mat distance;
  cv::distanceTransform(gaps, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);

  std::vector<Level> pyramid(1);
  pyramid[0].width = w;
  pyramid[0].height = h;
  pyramid[0].rgba = rgba->data;
  while (pyramid.back().width > 1 || pyramid.back().height > 1) pyramid.push_back(Pull(pyramid.back()));
  // The top: one pixel, the coverage-weighted mean colour of the image.
  float* top = pyramid.back().rgba.data();
  for (int c = 0; c < 3; ++c) top[c] /= top[3];
  top[3] = 1.0f;
  for (size_t l = pyramid.size() - 1; l > 0; --l) Push(pyramid[l], &pyramid[l - 1]);
  // Level 0, pushed, holds every pixel's fill; only those near enough take it.
  const std::vector<float>& filled = pyramid[0].rgba;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (rgba->at(x, y, 3) >= 1.0f || distance.at<float>(y, x) > max_depth) continue;
      for (int c = 0; c < 4; ++c) rgba->at(x, y, c) = filled[(static_cast<size_t>(y) * w + x) * 4 + c];
    }
  }
}

}  // namespace vdtm
