#include "eval/metrics.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace vdtm {

double PsnrFromMse(double mse) {
  if (!(mse > 0.0)) return kMaxPsnr;
  return std::min(kMaxPsnr, 10.0 * std::log10(1.0 / mse));
}

ImageScore CompareImages(const FloatImage& rendered, const FloatImage& truth, const FloatImage* use) {
  VDTM_CHECK(rendered.width == truth.width && rendered.height == truth.height);
  VDTM_CHECK(rendered.channels >= 3 && truth.channels >= 3);
  VDTM_CHECK(use == nullptr || (use->width == truth.width && use->height == truth.height));
  const int w = truth.width, h = truth.height;
  ImageScore score;
  const auto used = [&](int x, int y) { return use == nullptr || use->at(x, y) > 0.5f; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) score.pixels += used(x, y);
  }
  score.coverage = static_cast<double>(score.pixels) / (static_cast<double>(w) * h);
  if (score.pixels == 0) return score;

  constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;
  const cv::Size window(11, 11);
  double squared = 0.0, ssim = 0.0;
  for (int c = 0; c < 3; ++c) {
    cv::Mat a(h, w, CV_32F), b(h, w, CV_32F);
    for (int y = 0; y < h; ++y) {
      float* ra = a.ptr<float>(y);
      float* rb = b.ptr<float>(y);
      for (int x = 0; x < w; ++x) {
        ra[x] = LinearToSrgb(std::clamp(rendered.at(x, y, c), 0.0f, 1.0f));
        rb[x] = LinearToSrgb(std::clamp(truth.at(x, y, c), 0.0f, 1.0f));
      }
    }
    cv::Mat mu_a, mu_b, aa, bb, ab;
    cv::GaussianBlur(a, mu_a, window, 1.5, 1.5, cv::BORDER_REFLECT);
    cv::GaussianBlur(b, mu_b, window, 1.5, 1.5, cv::BORDER_REFLECT);
    cv::GaussianBlur(a.mul(a), aa, window, 1.5, 1.5, cv::BORDER_REFLECT);
    cv::GaussianBlur(b.mul(b), bb, window, 1.5, 1.5, cv::BORDER_REFLECT);
    cv::GaussianBlur(a.mul(b), ab, window, 1.5, 1.5, cv::BORDER_REFLECT);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (!used(x, y)) continue;
        const double d = static_cast<double>(a.at<float>(y, x)) - b.at<float>(y, x);
        squared += d * d;
        const double ma = mu_a.at<float>(y, x), mb = mu_b.at<float>(y, x);
        const double va = aa.at<float>(y, x) - ma * ma, vb = bb.at<float>(y, x) - mb * mb;
        const double cov = ab.at<float>(y, x) - ma * mb;
        ssim += ((2.0 * ma * mb + kC1) * (2.0 * cov + kC2)) / ((ma * ma + mb * mb + kC1) * (va + vb + kC2));
      }
    }
  }
  score.psnr = PsnrFromMse(squared / (3.0 * score.pixels));
  score.ssim = ssim / (3.0 * score.pixels);
  return score;
}

}  // namespace vdtm
