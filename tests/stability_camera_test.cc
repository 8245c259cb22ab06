// Numerical stability of the cameras at the extremes (issue 7), through the stages that use them:
// rendering from and to focal lengths of 0.1x to 100x the image size and a principal point far
// outside the image, photos from strongly distorted and wide-angle fisheye cameras resampled by
// the renderer (the unprojection converges or fails loudly, never a wrong ray), and 1 x 1 and
// 16000-pixel cameras handled as metadata (no full-size buffers).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "importers/colmap/colmap_io.h"
#include "render/coverage.h"
#include "render/camera_view.h"
#include "render/source_view.h"
#include "stability_test_util.h"
#include "testing/cameras.h"

namespace vdtm {
namespace {

using stability::AllFinite;
using stability::Capture;
using stability::ColouredPsnr;
using stability::CountState;
using stability::MakeRenderer;

// The box capture with the camera `camera` (pinhole) on a ring of radius `radius`.
Capture BoxCaptureWith(const Camera& camera, double radius) {
  Capture c;
  c.mesh = testing::MakeBox({-1, -0.7, -0.8}, {1, 0.7, 0.8});
  c.camera = camera;
  c.poses = testing::RingOfCameras(8, radius, -0.3 * radius);
  c.Photograph();
  return c;
}

// Renders the capture at its first photo (must reproduce it) and at a held-out view between two
// photos, printing and asserting both figures.
void ExpectRendersWell(const Capture& capture, const Rigid3d& heldout, const char* what,
                       double min_heldout_db = 28.0) {
  const Renderer renderer = MakeRenderer(capture);
  const RenderResult at_photo = renderer.Render(capture.intrinsics(), capture.poses[0]);
  const RenderResult novel = renderer.Render(capture.intrinsics(), heldout);
  ASSERT_TRUE(AllFinite(at_photo)) << what;
  ASSERT_TRUE(AllFinite(novel)) << what;
  const double psnr_photo = ColouredPsnr(at_photo, capture.photos[0]);
  const double psnr_novel = ColouredPsnr(novel, capture.Truth(heldout));
  std::printf("%s: at a photo %.1f dB, held-out %.1f dB over %zu px\n", what, psnr_photo,
              psnr_novel, CountState(novel, PixelState::kColoured));
  EXPECT_GE(psnr_photo, 45.0) << what;
  EXPECT_GE(psnr_novel, min_heldout_db) << what;
  EXPECT_GT(CountState(novel, PixelState::kColoured), 300u) << what;
}

TEST(StabilityCamera, FocalLengthsFromATenthToAHundredTimesTheImageSize) {
  const int w = 96, h = 72;
  for (const double factor : {1.0, 10.0, 100.0}) {
    // The ring's radius grows with the focal length, so the box keeps its size in the frame.
    const double radius = 4.7 * factor;
    const Capture capture = BoxCaptureWith(stability::PinholeCamera(w, h, factor * w), radius);
    char what[64];
    std::snprintf(what, sizeof what, "focal %gx the image width", factor);
    ExpectRendersWell(capture,
                      testing::RingOfCameras(1, 0.95 * radius, -0.25 * radius, 0.31)[0], what);
  }
  // Wide angles (focal 0.1x and 0.3x: 157 and 118 degrees across) from inside a room.
  for (const double factor : {0.1, 0.3}) {
    Capture capture;
    capture.mesh = testing::MakeBox({-5, -3, -5}, {5, 3, 5});
    capture.camera = stability::PinholeCamera(w, h, factor * w);
    capture.texture_scale = 1.5;
    capture.poses = testing::RingOfCameras(8, 1.5, 0.0);
    capture.Photograph();
    char what[64];
    std::snprintf(what, sizeof what, "focal %gx the image width (inside a room)", factor);
    ExpectRendersWell(capture, testing::RingOfCameras(1, 1.2, 0.3, 0.31)[0], what);
  }
}

// cam_from_world of a camera at `centre` whose image centre looks at `target` although its
// principal point lies elsewhere: LookAt, then turned so that the ray through the image centre
// points along the gaze.
Rigid3d AimImageCenter(const glm::dvec3& center, const glm::dvec3& target,
                       const PinholeIntrinsics& k) {
  const Rigid3d look = LookAt(center, target, {0, -1, 0});
  const glm::dvec3 ray = glm::normalize(
      glm::dvec3((k.width / 2.0 - k.cx) / k.fx, (k.height / 2.0 - k.cy) / k.fy, 1.0));
  const glm::dvec3 z(0, 0, 1);
  const glm::dquat turn =
      glm::angleAxis(std::acos(glm::dot(z, ray)), glm::normalize(glm::cross(z, ray)));
  Rigid3d out;
  out.rotation = glm::normalize(turn * look.rotation);
  out.translation = turn * look.translation;
  return out;
}

TEST(StabilityCamera, PrincipalPointFarFromTheCenter) {
  // (cx, cy) = (-1.5 W, 2 H): the principal point far outside the frame, for photos and views.
  const Camera camera = stability::PinholeCamera(96, 72, 90.0, -1.5 * 96, 2.0 * 72);
  Capture capture;
  capture.mesh = testing::MakeBox({-1, -0.7, -0.8}, {1, 0.7, 0.8});
  capture.camera = camera;
  const PinholeIntrinsics k = IdealPinholeOf(camera);
  for (int i = 0; i < 8; ++i) {
    const double a = 2.0 * M_PI * i / 8;
    capture.poses.push_back(
        AimImageCenter({5.0 * std::cos(a), -1.5, 5.0 * std::sin(a)}, {0, 0, 0}, k));
  }
  capture.Photograph();
  const double a = 0.31;
  ExpectRendersWell(capture, AimImageCenter({4.5 * std::cos(a), -1.0, 4.5 * std::sin(a)},
                                            {0, 0, 0}, k),
                    "principal point at (-1.5 W, 2 H)");
}

// Möller-Trumbore ray cast of the mesh in double: the nearest hit at t > 0, if any.
std::optional<glm::dvec3> CastRay(const TriangleMesh& mesh, const glm::dvec3& origin,
                                  const glm::dvec3& dir) {
  double best = INFINITY;
  for (const auto& f : mesh.faces) {
    const glm::dvec3 a = mesh.vertices[f[0]], e1 = mesh.vertices[f[1]] - a,
                     e2 = mesh.vertices[f[2]] - a;
    const glm::dvec3 p = glm::cross(dir, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-15) continue;
    const glm::dvec3 s = origin - a;
    const double u = glm::dot(s, p) / det;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(dir, q) / det;
    const double t = glm::dot(e2, q) / det;
    if (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t > 0.0 && t < best) best = t;
  }
  if (!std::isfinite(best)) return std::nullopt;
  return origin + best * dir;
}

// A photo through a camera of any model: per pixel centre the model's own unprojection, then the
// ray cast. Pixels whose unprojection fails are black. Counts converged and failed pixels, and
// checks that every converged ray re-projects onto its pixel (converge or fail, never lie).
struct DistortedPhoto {
  FloatImage rgb;
  int converged = 0, failed = 0, wrong = 0;
};

DistortedPhoto PhotographThrough(const Camera& camera, const Rigid3d& cam_from_world,
                                 const TriangleMesh& mesh, double texture_scale) {
  DistortedPhoto out;
  out.rgb = FloatImage(static_cast<int>(camera.width), static_cast<int>(camera.height), 3);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  for (int y = 0; y < out.rgb.height; ++y) {
    for (int x = 0; x < out.rgb.width; ++x) {
      const glm::dvec2 pixel(x + 0.5, y + 0.5);
      const std::optional<glm::dvec3> ray = camera.CamFromImage(pixel);
      if (!ray) {
        ++out.failed;
        continue;
      }
      ++out.converged;
      const std::optional<glm::dvec2> back = camera.ImageFromCam(*ray);
      if (!back || glm::length(*back - pixel) > 1e-6) ++out.wrong;
      const glm::dvec3 dir = world_from_cam.rotation * *ray;
      const std::optional<glm::dvec3> hit = CastRay(mesh, world_from_cam.translation, dir);
      if (!hit) continue;
      const glm::vec3 c = testing::ProceduralAlbedo(*hit, texture_scale);
      for (int ch = 0; ch < 3; ++ch) out.rgb.at(x, y, ch) = c[ch];
    }
  }
  return out;
}

// The stability scenes' small frames (96 x 72) by default.
Camera MakeCamera(CameraModelId model, std::vector<double> params, int w = 96, int h = 72) {
  return testing::MakeCamera(model, std::move(params), static_cast<uint64_t>(w),
                             static_cast<uint64_t>(h));
}

// Distorted photos of the box resampled by the renderer: rendered at their own poses through
// their ideal pinholes they must match the pinhole truth wherever the render colours a pixel.
void ExpectDistortedPhotosRenderTrue(const Camera& camera, double radius, const char* what,
                                     bool expect_failures) {
  const TriangleMesh mesh = testing::MakeBox({-1, -0.7, -0.8}, {1, 0.7, 0.8});
  const double texture_scale = 1.0;  // smooth: the resampling, not aliasing, is under test
  const std::vector<Rigid3d> poses = testing::RingOfCameras(6, radius, -0.3 * radius);
  std::vector<FloatImage> photos;
  int converged = 0, failed = 0, wrong = 0;
  for (const Rigid3d& pose : poses) {
    DistortedPhoto photo = PhotographThrough(camera, pose, mesh, texture_scale);
    converged += photo.converged;
    failed += photo.failed;
    wrong += photo.wrong;
    photos.push_back(std::move(photo.rgb));
  }
  const Renderer renderer = MakeRenderer(mesh, camera, poses, photos);
  const PinholeIntrinsics k = IdealPinholeOf(camera);
  // The renderer's resampling map: every pinhole pixel it fills must come from the photo pixel
  // whose own ray it is (past a fold of the distortion the forward projection lands on a pixel
  // that shows another ray: a ghost).
  const UndistortionMap map = UndistortionMap::Make(camera);
  int mapped = 0, ghosts = 0;
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const size_t i = static_cast<size_t>(y) * k.width + x;
      if (map.map_x[i] < -1.0f) continue;
      ++mapped;
      const glm::dvec2 ray((x + 0.5 - k.cx) / k.fx, (y + 0.5 - k.cy) / k.fy);
      const auto back = camera.CamFromImage({map.map_x[i] + 0.5, map.map_y[i] + 0.5});
      ghosts += !back || glm::length(glm::dvec2(back->x, back->y) - ray) > 1e-4 * (1 + glm::length(ray));
    }
  }
  const RenderResult r = renderer.Render(k, poses[0]);
  ASSERT_TRUE(AllFinite(r)) << what;
  // Scored away from the box's outline (2 px), where resampling blends box and background.
  const FloatImage truth = testing::RenderPhoto(mesh, k, poses[0], texture_scale);
  const double psnr = testing::PsnrSrgb(r.color, truth, [&](int x, int y) {
    if (r.state[r.gbuffer.Index(x, y)] != PixelState::kColoured) return false;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= k.width || ny >= k.height) return false;
        if (!r.gbuffer.Covered(r.gbuffer.Index(nx, ny))) return false;
      }
    }
    return true;
  });
  std::printf("%s: unprojection converged at %d px, failed loudly at %d, wrong at %d; "
              "resampling map fills %d of %d pinhole px, %d from another ray; resampled photo at "
              "its pose %.1f dB over %zu of %zu surface px\n",
              what, converged, failed, wrong, mapped, k.width * k.height, ghosts, psnr,
              CountState(r, PixelState::kColoured), r.gbuffer.CoveredCount());
  EXPECT_EQ(wrong, 0) << what;
  EXPECT_EQ(ghosts, 0) << what;
  if (expect_failures) {
    EXPECT_GT(failed, 0) << what;
  }
  EXPECT_GE(psnr, 30.0) << what;
  EXPECT_GT(CountState(r, PixelState::kColoured), r.gbuffer.CoveredCount() / 3) << what;
}

TEST(StabilityCamera, OpenCvStrongRadialDistortion) {
  // f = 60 on 96 x 72: the corners lie at r = 1, past the fold of k1 = -0.5 (r = 0.816) in the
  // pinhole image and past its largest distorted radius (0.544) in the photo.
  ExpectDistortedPhotosRenderTrue(
      MakeCamera(CameraModelId::kOpenCV, {60, 60, 48, 36, 0.5, 0, 0, 0}), 4.0, "OPENCV k1 = +0.5",
      false);
  ExpectDistortedPhotosRenderTrue(
      MakeCamera(CameraModelId::kOpenCV, {60, 60, 48, 36, -0.5, 0, 0, 0}), 4.0,
      "OPENCV k1 = -0.5", true);
}

TEST(StabilityCamera, FisheyeModelsAtWideAngles) {
  // Equidistant-like models with the image corners at ~95 degrees off axis (f = 60 px / 1.66
  // rad): the corners have no ray and must fail; everything else converges.
  const double f = 36.0;
  const double omega = 1.2;
  const Camera cameras[] = {
      MakeCamera(CameraModelId::kOpenCVFisheye, {f, f, 48, 36, -0.02, 0.003, 0, 0}),
      MakeCamera(CameraModelId::kSimpleRadialFisheye, {f, 48, 36, -0.02}),
      MakeCamera(CameraModelId::kRadialFisheye, {f, 48, 36, -0.02, 0.003}),
      MakeCamera(CameraModelId::kThinPrismFisheye,
                 {f, f, 48, 36, -0.02, 0.003, 0.001, -0.001, 0, 0, 0.001, 0.0005}),
      // FOV: 90 degrees at rd = pi / (2 omega) = 1.31, inside the corners (rd = 1.66).
      MakeCamera(CameraModelId::kFOV, {f, f, 48, 36, omega}),
  };
  for (const Camera& camera : cameras) {
    const std::string what = std::string(GetCameraModel(camera.model).name) + " at ~95 degrees";
    ExpectDistortedPhotosRenderTrue(camera, 3.0, what.c_str(), true);
  }
}

TEST(StabilityCamera, OneByOneAndSixteenThousandPixelCamerasAsMetadata) {
  const Capture box = stability::BoxCapture();
  const Renderer renderer = MakeRenderer(box);
  const Rigid3d pose = stability::BoxHeldoutPose();

  // 1 x 1: a view of one pixel, and a photo of one pixel as the only source.
  const Camera one = stability::PinholeCamera(1, 1, 1.2);
  const RenderResult single = renderer.Render(IdealPinholeOf(one), pose);
  ASSERT_TRUE(AllFinite(single));
  std::printf("1 x 1 view: state %d, colour (%.3f %.3f %.3f), alpha %.0f\n",
              static_cast<int>(single.state[0]), single.color.data[0], single.color.data[1],
              single.color.data[2], single.color.data[3]);
  EXPECT_EQ(single.state[0], PixelState::kColoured);
  FloatImage pixel(1, 1, 3);
  pixel.at(0, 0, 0) = 0.2f;
  pixel.at(0, 0, 1) = 0.5f;
  pixel.at(0, 0, 2) = 0.7f;
  const Renderer from_one = MakeRenderer(box.mesh, one, {pose}, {pixel});
  const RenderResult r = from_one.Render(box.intrinsics(), box.poses[0]);
  ASSERT_TRUE(AllFinite(r));
  // Sources are stored as 8-bit sRGB: the pixel's colour comes back as its nearest code.
  const float* decode = SrgbDecodeTable();
  const float stored[3] = {decode[EncodeSrgb8(0.2f)], decode[EncodeSrgb8(0.5f)],
                           decode[EncodeSrgb8(0.7f)]};
  size_t coloured = 0, exact = 0;
  for (size_t i = 0; i < r.state.size(); ++i) {
    if (r.state[i] == PixelState::kHole || r.state[i] == PixelState::kEmpty) continue;
    ++coloured;
    exact += std::abs(r.color.data[4 * i] - stored[0]) < 1e-5f &&
             std::abs(r.color.data[4 * i + 1] - stored[1]) < 1e-5f &&
             std::abs(r.color.data[4 * i + 2] - stored[2]) < 1e-5f;
  }
  std::printf("1 x 1 photo as the only source: %zu px coloured or filled, %zu with its colour\n",
              coloured, exact);
  EXPECT_GT(coloured, 0u);
  EXPECT_EQ(exact, coloured);

  // 16000 x 12000, pinhole and OPENCV: intrinsics, coverage and a view at 160 x 120 only.
  const Camera huge = stability::PinholeCamera(16000, 12000, 15000.0);
  const PinholeIntrinsics small = IdealPinholeOf(huge).FitWithin(160);
  EXPECT_EQ(small.width, 160);
  EXPECT_EQ(small.height, 120);
  EXPECT_NEAR(small.fx, 150.0, 1e-9);
  EXPECT_NEAR(small.cx, 80.0, 1e-9);
  const double coverage = ProxyCoverageFraction(huge, pose, box.mesh, 160);
  const ViewRender view = RenderCameraView(renderer, huge, pose, 160, 120);
  ASSERT_EQ(view.rgba.width, 160);
  ASSERT_TRUE(AllFinite(view.result));
  const double rendered_coverage =
      static_cast<double>(view.result.gbuffer.CoveredCount()) / (160.0 * 120.0);
  const FloatImage truth = testing::RenderPhoto(box.mesh, small, pose, box.texture_scale);
  const double psnr = ColouredPsnr(view.result, truth);
  const Camera huge_distorted =
      MakeCamera(CameraModelId::kOpenCV, {15000, 15000, 8000, 6000, -0.1, 0.01, 0, 0}, 16000,
                 12000);
  const ViewRender distorted = RenderCameraView(renderer, huge_distorted, pose, 160, 120);
  ASSERT_EQ(distorted.rgba.width, 160);
  ASSERT_EQ(distorted.rgba.height, 120);
  size_t opaque = 0;
  for (size_t i = 0; i < 160u * 120u; ++i) opaque += distorted.rgba.data[4 * i + 3] > 0.5f;
  std::printf("16000 px camera at 160 x 120: coverage %.4f (rendered %.4f), %.1f dB; OPENCV "
              "16000 px on a %d x %d canvas, %zu opaque px\n",
              coverage, rendered_coverage, psnr, distorted.result.gbuffer.width,
              distorted.result.gbuffer.height, opaque);
  EXPECT_NEAR(coverage, rendered_coverage, 1e-9);
  EXPECT_GE(psnr, 28.0);
  EXPECT_LE(distorted.result.gbuffer.width, 3 * 160);
  EXPECT_GT(opaque, 1000u);

  // COLMAP text and binary round trips keep both cameras bit for bit.
  for (const bool binary : {false, true}) {
    std::stringstream stream;
    std::vector<Camera> cameras = {one, huge, huge_distorted};
    for (size_t i = 0; i < cameras.size(); ++i) cameras[i].camera_id = static_cast<uint32_t>(i + 1);
    binary ? WriteCamerasBinary(stream, cameras) : WriteCamerasText(stream, cameras);
    std::vector<Camera> read = binary ? ReadCamerasBinary(stream, "cameras.bin")
                                      : ReadCamerasText(stream, "cameras.txt");
    ASSERT_EQ(read.size(), 3u);
    for (size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(read[i].width, cameras[i].width);
      EXPECT_EQ(read[i].height, cameras[i].height);
      EXPECT_EQ(read[i].params, cameras[i].params);
    }
  }
}

}  // namespace
}  // namespace vdtm
