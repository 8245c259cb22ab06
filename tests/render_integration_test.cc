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
#include <unistd.h>
#include <opencv2/imgproc.hpp>

#include "core/image_cv.h"
#include "eval/evaluation.h"
#include "eval/metrics.h"
#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "importers/project.h"
#include "render/camera_view.h"
#include "render_io/project_render.h"
#include "render/rasterizer.h"
#include "synth/scene.h"
#include "synth/synth.h"
#include "test_util.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

SynthOptions CaptureOptions() {
  SynthOptions options = testing::SmallCapture(24, 320, 240, 6, 2);
  return options;
}

// Regenerated when missing or older than any synth source file (the generator changed).
// ctest runs the tests of this file in parallel processes: each that finds no capture generates
// one into a folder of its own and renames it into place; the first rename wins, so a capture
// under the final name is always complete.
const fs::path& CaptureDir() {
  static const fs::path dir = [] {
    const fs::path d = fs::path(VDTM_BINARY_DIR) / "render_integration_capture";
    if (!fs::exists(d / "proxy.ply")) {
      const fs::path mine = d.string() + ".tmp-" + std::to_string(::getpid());
      fs::remove_all(mine);
      GenerateSyntheticCapture(CaptureOptions(), mine);
      std::error_code lost_the_race;
      fs::rename(mine, d, lost_the_race);
      if (lost_the_race) fs::remove_all(mine);
    }
    return d;
  }();
  return dir;
}

// 1 where `use(x, y)`: the pixels CompareImages (eval/metrics.h) scores.
template <typename Use>
FloatImage UseMask(int width, int height, Use use) {
  FloatImage mask(width, height, 1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) mask.at(x, y) = use(x, y) ? 1.0f : 0.0f;
  }
  return mask;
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
    // With exposure compensation the render at a source camera is the photo divided by its
    // estimated gain (render/exposure.h); exactly the photo where the gain is 1.
    FloatImage photo = ReadImageLinear(project.ImagePath(image));
    const glm::vec3 gain = renderer.exposure_gains()[i];
    for (size_t p = 0; p < photo.data.size(); ++p) {
      if (p % photo.channels < 3) photo.data[p] /= gain[static_cast<int>(p % photo.channels)];
    }
    const FloatImage validity = LoadValidity(project, image, photo);
    const ViewRender view = RenderCameraView(renderer, project.model.CameraOf(image),
                                             image.cam_from_world, 0, 0);
    const FloatImage use = UseMask(photo.width, photo.height, [&](int x, int y) {
      return view.rgba.at(x, y, 3) > 0.0f && validity.at(x, y) > 0.0f;
    });
    const ImageScore s = CompareImages(view.rgba, photo, &use);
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
  ImageScore mean[4];
  std::printf("%-26s %-20s %-20s %-20s %-20s\n", "held-out view (PSNR/SSIM)", labels[0], labels[1],
              labels[2], labels[3]);
  std::vector<std::vector<ImageScore>> table(heldout.images.size(),
                                              std::vector<ImageScore>(4));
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
      const FloatImage use = UseMask(truth.width, truth.height,
                                     [&](int x, int y) { return view.rgba.at(x, y, 3) > 0.0f; });
      table[v][m] = CompareImages(view.rgba, truth, &use);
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

// A plane through the sparse points (PCA, then refitted to the points within 2.5 median
// residuals), as a quad spanning the inliers' extent plus 15%: a hand-made proxy for a wall.
TriangleMesh FitPlaneProxy(const Reconstruction& model) {
  std::vector<glm::dvec3> points;
  for (const Point3D& p : model.points3D) points.push_back(p.xyz);
  glm::dvec3 center(0.0), normal(0.0), axis_u(0.0), axis_v(0.0);
  for (int round = 0; round < 3; ++round) {
    center = glm::dvec3(0.0);
    for (const glm::dvec3& p : points) center += p / static_cast<double>(points.size());
    cv::Mat cov(3, 3, CV_64F, cv::Scalar(0));
    for (const glm::dvec3& p : points) {
      const glm::dvec3 d = p - center;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) cov.at<double>(a, b) += d[a] * d[b];
      }
    }
    cv::Mat values, vectors;
    cv::eigen(cov, values, vectors);  // descending eigenvalues, rows are eigenvectors
    axis_u = {vectors.at<double>(0, 0), vectors.at<double>(0, 1), vectors.at<double>(0, 2)};
    axis_v = {vectors.at<double>(1, 0), vectors.at<double>(1, 1), vectors.at<double>(1, 2)};
    normal = {vectors.at<double>(2, 0), vectors.at<double>(2, 1), vectors.at<double>(2, 2)};
    std::vector<double> residuals;
    for (const glm::dvec3& p : points) residuals.push_back(std::abs(glm::dot(p - center, normal)));
    std::vector<double> sorted = residuals;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double limit = 2.5 * sorted[sorted.size() / 2];
    std::vector<glm::dvec3> inliers;
    for (size_t i = 0; i < points.size(); ++i) {
      if (residuals[i] <= limit) inliers.push_back(points[i]);
    }
    points.swap(inliers);
  }
  double lo_u = 1e300, hi_u = -1e300, lo_v = 1e300, hi_v = -1e300;
  for (const glm::dvec3& p : points) {
    lo_u = std::min(lo_u, glm::dot(p - center, axis_u));
    hi_u = std::max(hi_u, glm::dot(p - center, axis_u));
    lo_v = std::min(lo_v, glm::dot(p - center, axis_v));
    hi_v = std::max(hi_v, glm::dot(p - center, axis_v));
  }
  const double mu = 0.15 * (hi_u - lo_u), mv = 0.15 * (hi_v - lo_v);
  lo_u -= mu, hi_u += mu, lo_v -= mv, hi_v += mv;
  TriangleMesh mesh;
  mesh.vertices = {center + lo_u * axis_u + lo_v * axis_v, center + hi_u * axis_u + lo_v * axis_v,
                   center + hi_u * axis_u + hi_v * axis_v, center + lo_u * axis_u + hi_v * axis_v};
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

TEST(RenderIntegration, LundDoorLeaveOneOutOnAFittedPlane) {
  const fs::path dataset = fs::path(VDTM_SOURCE_DIR) / "../shared/datasets/lund_door";
  if (!fs::exists(dataset)) GTEST_SKIP() << "dataset missing";
  ProjectOptions options;
  options.project_dir = dataset;
  const Project project = LoadProject(options);
  const TriangleMesh plane = FitPlaneProxy(project.model);
  Renderer renderer(plane, RenderOptions{});
  const std::vector<std::string> names = AddProjectSources(project, {}, &renderer).names;
  ASSERT_EQ(names.size(), project.model.images.size());
  double mean_psnr = 0.0, mean_ssim = 0.0;
  int scored = 0;
  for (size_t i = 0; i < project.model.images.size(); ++i) {
    const Image& image = project.model.images[i];
    const Camera& camera = project.model.CameraOf(image);
    std::vector<bool> enabled(names.size(), true);
    enabled[i] = false;  // leave this photo out
    const int w = static_cast<int>(camera.width) / 4, h = static_cast<int>(camera.height) / 4;
    const ViewRender view = RenderCameraView(renderer, camera, image.cam_from_world, w, h, enabled);
    const FloatImage photo = ResizeArea(ReadImageLinear(project.ImagePath(image)), w, h);
    // Fully covered pixels (not the resampled rim).
    const FloatImage use =
        UseMask(w, h, [&](int x, int y) { return view.rgba.at(x, y, 3) > 0.999f; });
    const ImageScore s = CompareImages(view.rgba, photo, &use);
    const size_t covered = s.pixels;
    std::printf("lund_door leave-one-out %s: PSNR %.2f dB, SSIM %.4f over %.1f%% of the frame\n",
                image.name.c_str(), s.psnr, s.ssim, 100.0 * covered / (w * h));
    if (covered > static_cast<size_t>(w * h) / 10) {
      mean_psnr += s.psnr;
      mean_ssim += s.ssim;
      ++scored;
    }
  }
  ASSERT_GT(scored, 0);
  mean_psnr /= scored;
  mean_ssim /= scored;
  std::printf("lund_door leave-one-out mean over %d photos: PSNR %.2f dB, SSIM %.4f\n", scored,
              mean_psnr, mean_ssim);
  EXPECT_GT(mean_psnr, 18.0);
}

TEST(RenderIntegration, MasksKeepTheTreeOffTheFacade) {
  // Surface points that the tree hides in some photos: with masks (and pure blue) they take the
  // façade's colours from the other photos; without masks, the tree's colours leak onto the
  // façade. Scored on held-out views where those points are not hidden from the viewer.
  const Project project = LoadProject(CaptureProject());
  const SynthScene scene = BuildSynthScene();
  const glm::dvec3 crown = scene.tree_crown_center;
  const double radius = scene.tree_crown_radius * 1.15;
  const auto segment_hits_crown = [&](const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 d = b - a;
    const double t = std::clamp(glm::dot(crown - a, d) / glm::dot(d, d), 0.0, 1.0);
    return glm::length(a + t * d - crown) < radius;
  };
  Reconstruction heldout = ReadReconstruction(CaptureDir() / "truth/heldout/sparse/0");
  heldout.RebuildIndex();

  // Sources with masks, and with every mask file ignored and the blue paint left as colour.
  Renderer masked(*project.mesh, RenderOptions{});
  AddProjectSources(project, {}, &masked);
  Renderer unmasked(*project.mesh, RenderOptions{});
  {
    std::vector<FloatImage> photos;
    for (const Image& image : project.model.images) photos.push_back(ReadImageLinear(project.ImagePath(image)));
    std::vector<Renderer::SourceInput> inputs;
    for (size_t i = 0; i < photos.size(); ++i) {
      const Image& image = project.model.images[i];
      inputs.push_back({image.name, &project.model.CameraOf(image), image.cam_from_world, &photos[i], nullptr});
    }
    unmasked.AddSources(inputs);
  }
  double sq_masked = 0.0, sq_unmasked = 0.0;
  size_t n = 0;
  for (const Image& view : heldout.images) {
    const FloatImage truth = ReadImageLinear(CaptureDir() / "truth/heldout/images" / view.name);
    const Camera& camera = heldout.CameraOf(view);
    const ViewRender a = RenderCameraView(masked, camera, view.cam_from_world, 0, 0);
    const ViewRender b = RenderCameraView(unmasked, camera, view.cam_from_world, 0, 0);
    const GBuffer& g = a.result.gbuffer;
    const glm::dvec3 viewer = view.CenterInWorld();
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        const size_t i = g.Index(x, y);
        if (!g.Covered(i)) continue;
        const glm::dvec3 p = glm::dvec3(g.position[i]) + masked.frame().origin;
        if (segment_hits_crown(viewer, p)) continue;  // the viewer sees the tree here
        bool hidden_somewhere = false;
        for (const Image& photo : project.model.images) {
          hidden_somewhere |= segment_hits_crown(photo.CenterInWorld(), p);
        }
        if (!hidden_somewhere) continue;
        for (int c = 0; c < 3; ++c) {
          const double t = LinearToSrgb(std::clamp(truth.at(x, y, c), 0.0f, 1.0f));
          const double da = LinearToSrgb(std::clamp(a.rgba.at(x, y, c), 0.0f, 1.0f)) - t;
          const double db = LinearToSrgb(std::clamp(b.rgba.at(x, y, c), 0.0f, 1.0f)) - t;
          sq_masked += da * da;
          sq_unmasked += db * db;
        }
        ++n;
      }
    }
  }
  ASSERT_GT(n, 1000u) << "the held-out views should see façade points the tree hides elsewhere";
  const double psnr_masked = 10.0 * std::log10(3.0 * n / sq_masked);
  const double psnr_unmasked = 10.0 * std::log10(3.0 * n / sq_unmasked);
  std::printf("behind-the-tree region (%zu px): with masks %.2f dB, without masks %.2f dB\n", n,
              psnr_masked, psnr_unmasked);
  EXPECT_GT(psnr_masked, psnr_unmasked + 1.0);
}

TEST(RenderCommand, WritesPngAndExrWithLayers) {
  const fs::path out = fs::temp_directory_path() / ("vdtm_render_cli_" + std::to_string(::getpid()));
  fs::remove_all(out);
  fs::create_directories(out);
  const std::string base = std::string(VDTM_EXE) + " render " + CaptureDir().string() +
                           " --view heldout_00_ring.png --views " +
                           (CaptureDir() / "truth/heldout/sparse/0").string();
  auto r = test_util::RunCommand(base + " -o " + (out / "a.png").string() + " --layers " +
                                 (out / "layers").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const FloatImage png = ReadImageLinear(out / "a.png");
  EXPECT_EQ(png.width, 320);
  EXPECT_EQ(png.height, 240);
  for (const char* layer : {"total_weight.exr", "total_weight.png", "top_photo.png",
                            "top_photo_legend.png", "top_photo_legend.txt", "contributors.png",
                            "holes.png"}) {
    EXPECT_TRUE(fs::exists(out / "layers" / layer)) << layer;
  }
  r = test_util::RunCommand(base + " -o " + (out / "b.exr").string() + " --size 160x120 --no-fill");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadImageHeader(out / "b.exr").channels, 4);  // RGB + alpha
  EXPECT_EQ(ReadImageHeader(out / "b.exr").width, 160);
  // Leave-one-out of a source photo, and the errors a user can make.
  r = test_util::RunCommand(std::string(VDTM_EXE) + " render " + CaptureDir().string() +
                            " --view photo_03.png --leave-out -o " + (out / "c.png").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = test_util::RunCommand(base.substr(0, base.find(" --view")) + " --view nope.png -o " +
                            (out / "d.png").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("nope.png"), std::string::npos) << r.err;
  r = test_util::RunCommand(base + " --size 12by3 -o " + (out / "e.png").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(fs::exists(out / "e.png"));
  fs::remove_all(out);
}

}  // namespace
}  // namespace vdtm
