#include "refine/image_pyramid.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

namespace vdtm {

float GreyOf(const float* rgb) {
  const float y = 0.2126f * rgb[0] + 0.7152f * rgb[1] + 0.0722f * rgb[2];
  return LinearToSrgb(std::min(1.0f, std::max(0.0f, y)));
}

GreyPyramid::GreyPyramid(const FloatImage& linear_rgb, int levels, double sigma_pixels) {
  VDTM_CHECK(levels >= 1 && linear_rgb.channels >= 3 && !linear_rgb.empty());
  const int w = linear_rgb.width, h = linear_rgb.height;
  cv::Mat grey(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    float* row = grey.ptr<float>(y);
    for (int x = 0; x < w; ++x) row[x] = GreyOf(linear_rgb.pixel(x, y));
  }
  Build(grey, levels, sigma_pixels);
}

GreyPyramid::GreyPyramid(const Image8& srgb, int levels, double sigma_pixels) {
  VDTM_CHECK(levels >= 1 && srgb.channels >= 3 && !srgb.empty());
  const float* decode = SrgbDecodeTable();
  cv::Mat grey(srgb.height, srgb.width, CV_32F);
  for (int y = 0; y < srgb.height; ++y) {
    float* row = grey.ptr<float>(y);
    const uint8_t* in = srgb.data.data() + static_cast<size_t>(y) * srgb.width * srgb.channels;
    for (int x = 0; x < srgb.width; ++x, in += srgb.channels) {
      const float rgb[3] = {decode[in[0]], decode[in[1]], decode[in[2]]};
      row[x] = GreyOf(rgb);
    }
  }
  Build(grey, levels, sigma_pixels);
}

void GreyPyramid::Build(const cv::Mat& grey, int levels, double sigma_pixels) {
  const int w = grey.cols, h = grey.rows;
  cv::Mat level;
  if (sigma_pixels > 0.0) {
    cv::GaussianBlur(grey, level, cv::Size(0, 0), sigma_pixels, sigma_pixels, cv::BORDER_REPLICATE);
  } else {
    level = grey;
  }
  for (int l = 0; l < levels; ++l) {
    if (l > 0) {
      if (level.cols < 8 || level.rows < 8) break;
      cv::Mat down;
      cv::pyrDown(level, down, cv::Size(), cv::BORDER_REPLICATE);
      level = down;
    }
    std::vector<float> data(static_cast<size_t>(level.rows) * level.cols);
    for (int y = 0; y < level.rows; ++y) {
      const float* row = level.ptr<float>(y);
      std::copy(row, row + level.cols, data.begin() + static_cast<ptrdiff_t>(y) * level.cols);
    }
    data_.push_back(std::move(data));
    grids_.push_back(std::make_unique<PyramidLevelGrid>(data_.back().data(), level.cols, level.rows,
                                                        static_cast<double>(level.cols) / w,
                                                        static_cast<double>(level.rows) / h));
  }
}

double GreyPyramid::Sample(int l, double x, double y) const {
  const PyramidLevelGrid& g = level(l);
  double value = 0.0;
  g.interpolator.Evaluate(y * g.scale_y - 0.5, x * g.scale_x - 0.5, &value);
  return value;
}

double GreyPyramid::GradientMagnitude(int l, double x, double y) const {
  const PyramidLevelGrid& g = level(l);
  double value = 0.0, d_row = 0.0, d_col = 0.0;
  g.interpolator.Evaluate(y * g.scale_y - 0.5, x * g.scale_x - 0.5, &value, &d_row, &d_col);
  return std::hypot(d_col * g.scale_x, d_row * g.scale_y);
}

}  // namespace vdtm
