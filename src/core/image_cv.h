// OpenCV views of the core image types, and the resampling built on them. Header-only: core
// does not link OpenCV, so only modules that do (render and above) include this.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "core/image.h"

namespace vdtm {

// An OpenCV header over `image`'s pixels (no copy): CV_32FC(channels), row-major as stored.
inline cv::Mat MatView(FloatImage& image) {
  return cv::Mat(image.height, image.width, CV_32FC(image.channels), image.data.data());
}
// The same over a const image. OpenCV has no read-only Mat: the result is only ever read
// (a source of cv::resize / cv::remap), which is what makes the cast safe.
inline const cv::Mat MatView(const FloatImage& image) {
  return cv::Mat(image.height, image.width, CV_32FC(image.channels),
                 const_cast<float*>(image.data.data()));
}
// A read-only single-channel float plane of width x height (e.g. a cv::remap map).
inline const cv::Mat MatView(const std::vector<float>& plane, int width, int height) {
  return cv::Mat(height, width, CV_32F, const_cast<float*>(plane.data()));
}
// A read-only view of width x height 8-bit RGBA texels (CV_8UC4).
inline const cv::Mat MatView(const Rgba8* texels, int width, int height) {
  return cv::Mat(height, width, CV_8UC4, const_cast<Rgba8*>(texels));
}

// `image` resampled to width x height by area averaging (OpenCV INTER_AREA: the mean of the
// pixels each output pixel covers, in whatever space `image` is in; linear light for photos).
inline FloatImage ResizeArea(const FloatImage& image, int width, int height) {
  if (image.width == width && image.height == height) return image;
  FloatImage out(width, height, image.channels);
  cv::Mat dst = MatView(out);
  cv::resize(MatView(image), dst, dst.size(), 0, 0, cv::INTER_AREA);
  return out;
}

}  // namespace vdtm
