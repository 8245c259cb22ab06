// Blurred grey pyramids of the photographs for the photometric term (refine.h): the residuals
// read intensities with derivatives through ceres::BiCubicInterpolator, coarse level first, so
// that the basin of convergence spans several full-resolution pixels (the coarse-to-fine scheme
// of direct image alignment; Lucas & Kanade 1981, Bergen et al. 1992 "Hierarchical model-based
// motion estimation").
#pragma once

#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "core/image.h"
#include "refine/cost_functions.h"

namespace vdtm {

// Grey value of a linear-light RGB pixel: Rec. 709 luminance, sRGB-encoded so that equal steps
// are roughly equal perceived steps (dark and bright regions weigh alike).
float GreyOf(const float* rgb);

class GreyPyramid {
 public:
  // Level 0 is the photo at full size blurred by a Gaussian of `sigma_pixels`; level l + 1 is
  // level l blurred and halved (cv::pyrDown). `levels` >= 1.
  GreyPyramid(const FloatImage& linear_rgb, int levels, double sigma_pixels);
  // The same from an 8-bit sRGB photo (3 or more channels), decoded exactly (SrgbDecodeTable).
  GreyPyramid(const Image8& srgb, int levels, double sigma_pixels);

  int levels() const { return static_cast<int>(grids_.size()); }
  const PyramidLevelGrid& level(int l) const { return *grids_[static_cast<size_t>(l)]; }
  // Plain double lookup at full-resolution continuous pixel coordinates (centre at +0.5).
  double Sample(int l, double x, double y) const;
  // Gradient magnitude of level l at full-resolution coordinates, per full-resolution pixel.
  double GradientMagnitude(int l, double x, double y) const;

 private:
  void Build(const cv::Mat& grey, int levels, double sigma_pixels);
  std::vector<std::vector<float>> data_;
  std::vector<std::unique_ptr<PyramidLevelGrid>> grids_;
};

}  // namespace vdtm
