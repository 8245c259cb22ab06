// Image quality against a reference photograph: PSNR and SSIM (Wang, Bovik, Sheikh, Simoncelli
// 2004, "Image quality assessment: from error visibility to structural similarity": 11x11
// Gaussian window, sigma 1.5, K1 = 0.01, K2 = 0.03), both on the sRGB encodings in [0, 1] (what a
// viewer sees), averaged over the three colour channels.
#pragma once

#include <cstddef>

#include "core/image.h"

namespace vdtm {

struct ImageScore {
  double psnr = 0.0;      // dB; kMaxPsnr when the images agree exactly
  double ssim = 0.0;      // mean SSIM over the scored pixels
  double coverage = 0.0;  // scored pixels / all pixels
  size_t pixels = 0;      // scored pixels
};

inline constexpr double kMaxPsnr = 100.0;

// `rendered` and `truth` are linear RGB (3 or more channels, extra ones ignored) of one size.
// `use` (1 channel, > 0.5 = score this pixel) restricts both metrics, e.g. to pixels the render
// covered; null scores every pixel. SSIM windows see the whole image; only their centres are
// restricted.
ImageScore CompareImages(const FloatImage& rendered, const FloatImage& truth,
                         const FloatImage* use = nullptr);

// PSNR of a mean squared error of values in [0, 1].
double PsnrFromMse(double mse);

}  // namespace vdtm
