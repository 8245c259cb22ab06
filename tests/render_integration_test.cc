// The renderer on the synthetic capture (`vdtm synth`): epipole consistency, held-out views
// against the baselines, occluder masking, and the command line. The capture is generated once
// into the build folder (same options and seed give the same bytes).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "importers/project.h"
#include "render/project_render.h"
#include "render/rasterizer.h"
#include "synth/scene.h"
#include "synth/synth.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

SynthOptions CaptureOptions() {
  SynthOptions options;
  options.num_photos = 24;
  options.width = 320;
  options.height = 240;
  options.samples = 2;
  options.num_heldout = 6;
  return options;
}

const fs::path& CaptureDir() {
  static const fs::path dir = [] {
    const fs::path d = fs::path(VDTM_BINARY_DIR) / "render_integration_capture";
    if (!fs::exists(d / "done")) {
      fs::remove_all(d);
      GenerateSyntheticCapture(CaptureOptions(), d);
      std::ofstream(d / "done") << "ok\n";
    }
    return d;
  }();
  return dir;
}

// PSNR and SSIM (Wang et al. 2004: 11x11 Gaussian window, sigma 1.5) of the sRGB encodings,
// over pixels where `use` is non-zero.
struct Score {
  double psnr = 0.0;
  double ssim = 0.0;
};

Score Compare(const FloatImage& a, const FloatImage& b, const cv::Mat& use) {
  const int w = a.width, h = a.height;
  double sq = 0.0;
  size_t n = 0;
  double ssim_sum = 0.0;
  for (int c = 0; c < 3; ++c) {
    cv::Mat x(h, w, CV_64F), y(h, w, CV_64F);
    for (int j = 0; j < h; ++j) {
      for (int i = 0; i < w; ++i) {
        x.at<double>(j, i) = LinearToSrgb(std::clamp(a.at(i, j, c), 0.0f, 1.0f));
        y.at<double>(j, i) = LinearToSrgb(std::clamp(b.at(i, j, c), 0.0f, 1.0f));
      }
    }
    cv::Mat mx, my, sxx, syy, sxy;
    const cv::Size window(11, 11);
    cv::GaussianBlur(x, mx, window, 1.5);
    cv::GaussianBlur(y, my, window, 1.5);
    cv::GaussianBlur(x.mul(x), sxx, window, 1.5);
    cv::GaussianBlur(y.mul(y), syy, window, 1.5);
    cv::GaussianBlur(x.mul(y), sxy, window, 1.5);
    const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
    for (int j = 0; j < h; ++j) {
      for (int i = 0; i < w; ++i) {
        if (!use.at<uint8_t>(j, i)) continue;
        const double d = x.at<double>(j, i) - y.at<double>(j, i);
        sq += d * d;
        ++n;
        const double ux = mx.at<double>(j, i), uy = my.at<double>(j, i);
        const double vx = sxx.at<double>(j, i) - ux * ux, vy = syy.at<double>(j, i) - uy * uy;
        const double cxy = sxy.at<double>(j, i) - ux * uy;
        ssim_sum += ((2 * ux * uy + c1) * (2 * cxy + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2));
      }
    }
  }
  Score s;
  if (n == 0) return s;
  const double mse = sq / n;
  s.psnr = mse > 0 ? 10.0 * std::log10(1.0 / mse) : 200.0;
  s.ssim = ssim_sum / n;
  return s;
}

ProjectOptions CaptureProject() {
  ProjectOptions options;
  options.project_dir = CaptureDir();
  return options;
}

TEST(RenderIntegration, EpipoleConsistencyOnTheSyntheticCapture) {
  const Project project = LoadProject(CaptureProject());
  ASSERT_TRUE(project.mesh.has_value());
  Renderer renderer(*project.mesh, RenderOptions{});
  AddProjectSources(project, {}, &renderer);
  double worst = 1e9;
  for (size_t i = 0; i < project.model.images.size(); ++i) {
    const Image& image = project.model.images[i];
    const FloatImage photo = ReadImageLinear(project.ImagePath(image));
    const FloatImage validity = LoadValidity(project, image, photo);
    const ViewRender view = RenderCameraView(renderer, project.model.CameraOf(image),
                                             image.cam_from_world, 0, 0);
    cv::Mat use(photo.height, photo.width, CV_8U, cv::Scalar(0));
    for (int y = 0; y < photo.height; ++y) {
      for (int x = 0; x < photo.width; ++x) {
        use.at<uint8_t>(y, x) = view.rgba.at(x, y, 3) > 0.0f && validity.at(x, y) > 0.0f;
      }
    }
    const Score s = Compare(view.rgba, photo, use);
    worst = std::min(worst, s.psnr);
    EXPECT_GE(s.psnr, 45.0) << image.name;
  }
  std::printf("epipole consistency: worst photo %.1f dB over covered, unmasked pixels\n", worst);
}

TEST(RenderIntegration, HeldOutViewsBeatTheBaselines) {
  const Project project = LoadProject(CaptureProject());
  Reconstruction heldout = ReadReconstruction(CaptureDir() / "truth/heldout/sparse/0");
  heldout.RebuildIndex();
  ASSERT_FALSE(heldout.images.empty());
  const BlendMode modes[4] = {BlendMode::kViewDependent, BlendMode::kNearestPhoto,
                              BlendMode::kBestPerFace, BlendMode::kAverage};
  const char* labels[4] = {"vdtm", "nearest photo", "best photo per face", "unweighted average"};
  Score mean[4];
  std::printf("%-26s %-20s %-20s %-20s %-20s\n", "held-out view (PSNR/SSIM)", labels[0], labels[1],
              labels[2], labels[3]);
  std::vector<std::vector<Score>> table(heldout.images.size(), std::vector<Score>(4));
  for (int m = 0; m < 4; ++m) {
    RenderOptions options;
    options.blend = modes[m];
    Renderer renderer(*project.mesh, options);
    AddProjectSources(project, {}, &renderer);
    for (size_t v = 0; v < heldout.images.size(); ++v) {
      const Image& image = heldout.images[v];
      const FloatImage truth =
          ReadImageLinear(CaptureDir() / "truth/heldout/images" / image.name);
      const ViewRender view =
          RenderCameraView(renderer, heldout.CameraOf(image), image.cam_from_world, 0, 0);
      cv::Mat use(truth.height, truth.width, CV_8U, cv::Scalar(0));
      for (int y = 0; y < truth.height; ++y) {
        for (int x = 0; x < truth.width; ++x) use.at<uint8_t>(y, x) = view.rgba.at(x, y, 3) > 0.0f;
      }
      table[v][m] = Compare(view.rgba, truth, use);
      mean[m].psnr += table[v][m].psnr / heldout.images.size();
      mean[m].ssim += table[v][m].ssim / heldout.images.size();
    }
  }
  for (size_t v = 0; v < heldout.images.size(); ++v) {
    std::printf("%-26s", heldout.images[v].name.c_str());
    for (int m = 0; m < 4; ++m) std::printf(" %6.2f dB / %.4f  ", table[v][m].psnr, table[v][m].ssim);
    std::printf("\n");
  }
  std::printf("%-26s", "mean");
  for (int m = 0; m < 4; ++m) std::printf(" %6.2f dB / %.4f  ", mean[m].psnr, mean[m].ssim);
  std::printf("\n");
  for (int m = 1; m < 4; ++m) {
    EXPECT_GT(mean[0].psnr, mean[m].psnr) << labels[m];
    std::printf("vdtm vs %s: %+.2f dB PSNR, %+.4f SSIM\n", labels[m], mean[0].psnr - mean[m].psnr,
                mean[0].ssim - mean[m].ssim);
  }
}

}  // namespace
}  // namespace vdtm
