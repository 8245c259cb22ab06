// Numerical stability of the renderer at the extremes of its range (issue 7): huge coordinates,
// tiny and huge scales, a virtual camera on a photo, grazing angles, the near plane, degenerate
// proxies and the blending weights' corner cases. Each case asserts a figure and prints it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "render/fitness.h"
#include "stability_test_util.h"

namespace vdtm {
namespace {

using stability::AllFinite;
using stability::BoxCapture;
using stability::BoxHeldoutPose;
using stability::Capture;
using stability::ColouredPsnr;
using stability::CountSpeckle;
using stability::CountState;
using stability::GridPlane;
using stability::MakeRenderer;
using stability::PsnrBetween;
using stability::Transformed;

// The capture under world' = scale * world + offset, rendered at the held-out view: its PSNR
// against the truth must match the untransformed render's within 0.05 dB.
void ExpectSimilarityInvariant(const Capture& capture, double scale, const glm::dvec3& offset,
                               const char* what) {
  const Rigid3d heldout = BoxHeldoutPose();
  const FloatImage truth = capture.Truth(heldout);
  const RenderResult reference = MakeRenderer(capture).Render(capture.intrinsics(), heldout);
  std::vector<Rigid3d> poses;
  for (const Rigid3d& pose : capture.poses) poses.push_back(Transformed(pose, scale, offset));
  const Renderer moved = MakeRenderer(Transformed(capture.mesh, scale, offset), capture.camera,
                                      poses, capture.photos);
  const RenderResult r = moved.Render(capture.intrinsics(), Transformed(heldout, scale, offset));
  ASSERT_TRUE(AllFinite(r)) << what;
  const double psnr_reference = ColouredPsnr(reference, truth);
  const double psnr = ColouredPsnr(r, truth);
  const double between = PsnrBetween(r, reference);
  std::printf("%s: %.3f dB vs untransformed %.3f dB (delta %.4f dB); renders agree to %.1f dB; "
              "coloured %zu vs %zu px\n",
              what, psnr, psnr_reference, psnr - psnr_reference, between,
              CountState(r, PixelState::kColoured), CountState(reference, PixelState::kColoured));
  EXPECT_GT(psnr_reference, 25.0);  // a sanity check: 96 x 72 px, point-sampled truth
  EXPECT_NEAR(psnr, psnr_reference, 0.05) << what;
  EXPECT_EQ(CountState(r, PixelState::kColoured), CountState(reference, PixelState::kColoured))
      << what;
}

TEST(StabilityRender, LargeCoordinatesMatchTheUntranslatedRender) {
  const Capture capture = BoxCapture();
  const glm::dvec3 direction(0.6, -0.48, 0.64);  // unit, not along an axis
  for (const double t : {1e3, 1e6, 1e7}) {
    char what[64];
    std::snprintf(what, sizeof what, "translated by %.0e", t);
    ExpectSimilarityInvariant(capture, 1.0, t * direction, what);
  }
}

TEST(StabilityRender, ScaledCaptureGivesTheSameImage) {
  const Capture capture = BoxCapture();
  for (const double s : {1e-3, 1e3}) {
    char what[64];
    std::snprintf(what, sizeof what, "scaled by %.0e", s);
    ExpectSimilarityInvariant(capture, s, glm::dvec3(0.0), what);
  }
  // Both at once: a millimetre-sized capture far from the origin.
  ExpectSimilarityInvariant(capture, 1e-3, glm::dvec3(1e4, 2e3, -5e3), "scaled 1e-3, moved 1e4");
}

// A pose moved by `distance` along a fixed direction and turned by `angle` radians.
Rigid3d Nudged(const Rigid3d& cam_from_world, double distance, double angle) {
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  Rigid3d moved = world_from_cam;
  moved.translation += distance * glm::normalize(glm::dvec3(1.0, 2.0, -1.5));
  moved.rotation = glm::normalize(
      world_from_cam.rotation * glm::angleAxis(angle, glm::normalize(glm::dvec3(0.3, 1.0, 0.2))));
  return moved.Inverse();
}

TEST(StabilityRender, CoincidentVirtualCameraReproducesThePhoto) {
  const Capture capture = BoxCapture();
  const Renderer renderer = MakeRenderer(capture);
  const glm::dvec3 offset(3e6, -1e6, 2e6);
  std::vector<Rigid3d> far_poses;
  for (const Rigid3d& pose : capture.poses) far_poses.push_back(Transformed(pose, 1.0, offset));
  const Renderer far_renderer = MakeRenderer(Transformed(capture.mesh, 1.0, offset),
                                             capture.camera, far_poses, capture.photos);
  for (const int i : {0, 3}) {
    struct Case {
      const char* what;
      const Renderer* renderer;
      Rigid3d pose;
    };
    const Case cases[] = {
        {"exactly at the photo", &renderer, capture.poses[i]},
        {"1e-9 away (position and angle)", &renderer, Nudged(capture.poses[i], 1e-9, 1e-9)},
        {"exactly at the photo, scene at 1e6", &far_renderer, far_poses[i]},
        {"1e-9 of the scene away, scene at 1e6", &far_renderer,
         Nudged(far_poses[i], 1e-9 * 2.0, 1e-9)},
    };
    for (const Case& c : cases) {
      const RenderResult r = c.renderer->Render(capture.intrinsics(), c.pose);
      ASSERT_TRUE(AllFinite(r)) << c.what;
      const double psnr = ColouredPsnr(r, capture.photos[i]);
      std::printf("photo %d, virtual camera %s: %.1f dB, %zu holes\n", i, c.what, psnr,
                  CountState(r, PixelState::kHole) + CountState(r, PixelState::kFilled));
      EXPECT_GE(psnr, 45.0) << c.what;
      EXPECT_EQ(CountState(r, PixelState::kHole) + CountState(r, PixelState::kFilled), 0u)
          << c.what;
      EXPECT_EQ(CountState(r, PixelState::kColoured), r.gbuffer.CoveredCount()) << c.what;
    }
  }
}

// A ground plane z = 0, finely tessellated (so that depth lookups cross face boundaries), seen
// at `incidence_deg` from its normal at the target T = (10, 0, 0) by the virtual camera V
// (at height 10 / tan(incidence), looking at T) and by two photos 5 degrees off V's ray at T:
// A towards the normal (less oblique), B around the normal (as oblique as V).
struct GrazingScene {
  double incidence_deg;
  TriangleMesh mesh = GridPlane(-1.0, 31.0, -16.0, 16.0, 32, 32);
  Camera camera = stability::PinholeCamera(96, 72, 90.0);
  glm::dvec3 target{10.0, 0.0, 0.0};
  glm::dvec3 v_center, a_center, b_center;
  double alpha = 5.0 * M_PI / 180.0;

  explicit GrazingScene(double incidence) : incidence_deg(incidence) {
    const double theta = incidence * M_PI / 180.0;
    const double distance = 10.0 / std::sin(theta);
    const auto at = [&](double incidence_rad, double azimuth) {
      return target + distance * glm::dvec3(-std::sin(incidence_rad) * std::cos(azimuth),
                                             std::sin(incidence_rad) * std::sin(azimuth),
                                             std::cos(incidence_rad));
    };
    v_center = at(theta, 0.0);
    a_center = at(theta - alpha, 0.0);
    // The azimuth that puts B alpha off V's ray: cos alpha = cos^2 theta + sin^2 theta cos beta.
    const double c = std::cos(theta), s = std::sin(theta);
    b_center = at(theta, std::acos((std::cos(alpha) - c * c) / (s * s)));
  }
  Rigid3d Pose(const glm::dvec3& center) const { return LookAt(center, target, {0, 0, 1}); }
};

// Pixel distance in photo `source` from the world point t (on the plane) to the plane's edge
// straight behind it as the photo sees it, i.e. to the silhouette beyond t.
double PixelsToFarEdge(const Renderer& renderer, int source, const glm::dvec3& t) {
  const ViewCamera& cam = renderer.sources()[source].camera;
  const glm::dvec3 c = glm::dvec3(cam.center) + renderer.frame().origin;
  const glm::dvec3 g = glm::normalize(glm::dvec3(t.x - c.x, t.y - c.y, 0.0));
  double along = INFINITY;  // to the boundary of [-1, 31] x [-16, 16]
  if (g.x > 0) along = std::min(along, (31.0 - t.x) / g.x);
  if (g.x < 0) along = std::min(along, (-1.0 - t.x) / g.x);
  if (g.y > 0) along = std::min(along, (16.0 - t.y) / g.y);
  if (g.y < 0) along = std::min(along, (-16.0 - t.y) / g.y);
  const auto pixel = [&](const glm::dvec3& w) {
    const glm::dvec3 q = glm::dmat3(cam.rotation) * (w - renderer.frame().origin) +
                         glm::dvec3(cam.translation);
    return glm::dvec2(cam.intrinsics.fx * q.x / q.z, cam.intrinsics.fy * q.y / q.z);
  };
  return glm::length(pixel(t + along * g) - pixel(t));
}

// Pixels of a one-photo render whose surface point that photo sees well inside its frame (6 px
// from the border; nothing occludes a plane) but which are not coloured: false silhouettes or
// failed depth tests. Points beyond x = 25 (near the plane's far edge) are left out.
size_t WronglyUnseen(const RenderResult& r, const Renderer& renderer, int source) {
  const ViewCamera& cam = renderer.sources()[source].camera;
  const PinholeIntrinsics& k = cam.intrinsics;
  size_t n = 0;
  for (size_t i = 0; i < r.state.size(); ++i) {
    if (!r.gbuffer.Covered(i) || r.gbuffer.position[i].x + renderer.frame().origin.x > 25.0) continue;
    const glm::dvec3 q = glm::dmat3(cam.rotation) * glm::dvec3(r.gbuffer.position[i]) +
                         glm::dvec3(cam.translation);
    if (!(q.z > 0.0)) continue;
    const double u = k.fx * q.x / q.z + k.cx, v = k.fy * q.y / q.z + k.cy;
    const double margin = 6.0;
    if (u < margin || v < margin || u > k.width - margin || v > k.height - margin) continue;
    n += r.state[i] != PixelState::kColoured;
  }
  return n;
}

// The feather ramp of a 96 x 72 photo: SourceViewOptions::feather_fraction of its diagonal.
constexpr double kFeatherRampPx = 0.03 * 120.0;

// The feather weight of `source` where the local point p projects (1 = fully trusted).
float FeatherAt(const Renderer& renderer, int source, const glm::vec3& p) {
  const SourceView& view = renderer.sources()[source];
  const glm::vec3 q = view.camera.CamFromLocal(p);
  const PinholeIntrinsics& k = view.camera.intrinsics;
  return SampleBilinear(view, static_cast<float>(k.fx * q.x / q.z + k.cx),
                        static_cast<float>(k.fy * q.y / q.z + k.cy))
      .w;
}

TEST(StabilityRender, GrazingAnglesKeepWeightsFiniteAndPenaliseObliquePhotos) {
  for (const double incidence : {80.0, 89.0, 89.9}) {
    const GrazingScene scene(incidence);
    Capture capture;
    capture.mesh = scene.mesh;
    capture.camera = scene.camera;
    capture.poses = {scene.Pose(scene.a_center), scene.Pose(scene.b_center)};
    capture.texture_scale = 2.0;
    capture.Photograph();
    RenderOptions options;
    options.fill_holes = false;
    options.source.mipmaps = false;  // the feather at T is then the photo's own, not a mip mean
    const Renderer renderer = MakeRenderer(capture, options);
    const PinholeIntrinsics k = capture.intrinsics();
    const Rigid3d v_pose = scene.Pose(scene.v_center);

    // Each photo alone: its weight at the pixel nearest T is feather / D.
    const RenderResult only_a = renderer.Render(k, v_pose, {true, false});
    const RenderResult only_b = renderer.Render(k, v_pose, {false, true});
    const RenderResult both = renderer.Render(k, v_pose);
    for (const RenderResult* r : {&only_a, &only_b, &both}) ASSERT_TRUE(AllFinite(*r));
    const int px = k.width / 2, py = k.height / 2;
    const size_t i = both.gbuffer.Index(px, py);
    ASSERT_TRUE(both.gbuffer.Covered(i)) << incidence;
    ASSERT_EQ(only_a.state[i], PixelState::kColoured) << incidence;
    ASSERT_EQ(only_b.state[i], PixelState::kColoured) << incidence;
    // Expected ratio from the thesis penalty in double at the pixel's surface point.
    const glm::vec3 p_local = both.gbuffer.position[i];
    const glm::dvec3 p = glm::dvec3(p_local) + renderer.frame().origin;
    const glm::dvec3 n(0, 0, 1), uv = glm::normalize(p - scene.v_center);
    const auto penalty = [&](const glm::dvec3& c) {
      const glm::dvec3 u = glm::normalize(p - c);
      return glm::length(glm::cross(u, uv)) / std::abs(glm::dot(n, u));
    };
    const float feather_a = FeatherAt(renderer, 0, p_local), feather_b = FeatherAt(renderer, 1, p_local);
    // Alone, a photo is short of the k+1 slots: ULR's threshold is (k+1) / its slot share times
    // its penalty (SlotThreshold), so w = feather (1 - share / (k+1)) / D.
    const double slots = options.k + 1;
    const double expected = penalty(scene.b_center) / penalty(scene.a_center) * feather_a / feather_b *
                            (1.0 - SlotShare(feather_a) / slots) / (1.0 - SlotShare(feather_b) / slots);
    const double measured = only_a.total_weight[i] / only_b.total_weight[i];
    const size_t unseen_a = WronglyUnseen(only_a, renderer, 0);
    const size_t unseen_b = WronglyUnseen(only_b, renderer, 1);
    std::printf("incidence %.1f deg: w_A / w_B = %.4g (thesis penalty ratio x feathers %.4g; "
                "feathers at T %.3f, %.3f), top source %d; seen yet not coloured A %zu / B %zu "
                "px, speckle %zu / %zu / %zu px\n",
                incidence, measured, expected, feather_a, feather_b, both.top_source[i], unseen_a,
                unseen_b, CountSpeckle(only_a), CountSpeckle(only_b), CountSpeckle(both));
    EXPECT_GT(penalty(scene.b_center), penalty(scene.a_center));
    EXPECT_NEAR(measured / expected, 1.0, 0.02) << incidence;
    EXPECT_EQ(both.top_source[i], 0) << "the less oblique photo A must dominate";
    // A continuous plane has no silhouette at T, only its far edge: each photo trusts T fully
    // unless that edge lies within the feather ramp of T in the photo (at 89 degrees and more,
    // the whole plane beyond T spans about a pixel).
    for (const int j : {0, 1}) {
      const double edge_px = PixelsToFarEdge(renderer, j, p);
      const float feather = j == 0 ? feather_a : feather_b;
      std::printf("  photo %c: far edge %.2f px from T, feather %.3f\n", "AB"[j], edge_px, feather);
      if (edge_px > kFeatherRampPx + 1.5) {
        EXPECT_GT(feather, 0.99f) << incidence << " " << j;
      }
    }
    for (size_t j = 0; j < both.state.size(); ++j) {
      if (both.state[j] != PixelState::kColoured) continue;
      EXPECT_GT(both.total_weight[j], 0.0f);
    }
    // No speckle: where a photo sees the plane, the depth test and the feather let it in.
    EXPECT_EQ(unseen_a, 0u) << incidence;
    EXPECT_EQ(unseen_b, 0u) << incidence;
    EXPECT_EQ(CountSpeckle(both), 0u) << incidence;
    // Coincident at grazing incidence: V itself as a photo reproduces it.
    Capture with_v = capture;
    with_v.poses.push_back(v_pose);
    with_v.Photograph();
    const RenderResult at_v = MakeRenderer(with_v, options).Render(k, v_pose);
    const double psnr = ColouredPsnr(at_v, with_v.photos.back());
    std::printf("incidence %.1f deg, virtual camera on a photo: %.1f dB, %zu holes\n", incidence,
                psnr, CountState(at_v, PixelState::kHole));
    EXPECT_GE(psnr, 45.0);
    EXPECT_EQ(CountState(at_v, PixelState::kHole), 0u) << incidence;
  }
}

// Ground z = 0 over [0, 20] x [-5, 5] and a wall x = 12 (z in [0, 3]) facing -x; the cameras
// stand on the ground inside the proxy's bounding box, so ground faces cross their camera plane.
TriangleMesh GroundAndWall() {
  TriangleMesh mesh = GridPlane(0.0, 20.0, -5.0, 5.0, 40, 20);
  const uint32_t base = static_cast<uint32_t>(mesh.vertices.size());
  const int ny = 10, nz = 3;
  for (int k = 0; k <= nz; ++k) {
    for (int j = 0; j <= ny; ++j) mesh.vertices.push_back({12.0, -5.0 + 10.0 * j / ny, 3.0 * k / nz});
  }
  const auto v = [&](int j, int k) { return base + static_cast<uint32_t>(k * (ny + 1) + j); };
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      // Counter-clockwise seen from -x.
      mesh.faces.push_back({v(j, k), v(j, k + 1), v(j + 1, k + 1)});
      mesh.faces.push_back({v(j, k), v(j + 1, k + 1), v(j + 1, k)});
    }
  }
  return mesh;
}

// Whether the pixel's ray hits the ground or the wall of GroundAndWall() (double ray casting).
bool AnalyticHit(const glm::dvec3& c, const glm::dvec3& dir) {
  double t_wall = INFINITY, t_ground = INFINITY;
  if (dir.x > 0.0) {
    const double t = (12.0 - c.x) / dir.x;
    const glm::dvec3 q = c + t * dir;
    if (std::abs(q.y) <= 5.0 && q.z >= 0.0 && q.z <= 3.0) t_wall = t;
  }
  if (dir.z < 0.0) {
    const double t = -c.z / dir.z;
    const glm::dvec3 q = c + t * dir;
    if (q.x >= 0.0 && q.x <= 20.0 && std::abs(q.y) <= 5.0) t_ground = t;
  }
  return std::isfinite(std::min(t_wall, t_ground));
}

TEST(StabilityRender, NearPlaneCameraInsideTheBoundingBoxClipsWithoutWrapAround) {
  Capture capture;
  capture.mesh = GroundAndWall();
  capture.camera = stability::PinholeCamera(96, 72, 60.0);
  capture.texture_scale = 1.0;
  for (const glm::dvec3& c : {glm::dvec3(1.5, -1.0, 1.2), glm::dvec3(2.5, 1.0, 0.8),
                              glm::dvec3(3.0, 0.0, 1.5), glm::dvec3(1.0, 0.5, 1.0),
                              glm::dvec3(2.0, -0.3, 0.6)}) {
    capture.poses.push_back(LookAt(c, {12.0, 0.0, 1.0}, {0, 0, 1}));
  }
  capture.Photograph();
  const Renderer renderer = MakeRenderer(capture);
  const PinholeIntrinsics k = capture.intrinsics();
  struct View {
    const char* what;
    glm::dvec3 center, target;
  };
  const View views[] = {
      {"looking at the wall", {2.2, 0.3, 1.0}, {12.0, -0.5, 1.4}},
      // Horizontal gaze from x = 2: the ground vertices at x = 2 lie on the camera plane.
      {"ground vertices on the camera plane", {2.0, 0.2537, 1.0}, {12.0, 0.2537, 1.0}},
      {"looking down, ground behind and below", {2.0, 0.0, 0.5}, {6.0, 0.0, 0.0}},
      {"1e-4 above the ground", {2.0, 0.0, 1e-4}, {12.0, 0.0, 1.0}},
  };
  for (const View& view : views) {
    const Rigid3d pose = LookAt(view.center, view.target, {0, 0, 1});
    const RenderResult r = renderer.Render(k, pose);
    ASSERT_TRUE(AllFinite(r)) << view.what;
    const glm::dmat3 world_from_cam = glm::transpose(pose.RotationMatrix());
    int mismatches = 0;
    for (int y = 0; y < k.height; ++y) {
      for (int x = 0; x < k.width; ++x) {
        const glm::dvec3 ray((x + 0.5 - k.cx) / k.fx, (y + 0.5 - k.cy) / k.fy, 1.0);
        const bool hit = AnalyticHit(view.center, world_from_cam * ray);
        mismatches += hit != r.gbuffer.Covered(r.gbuffer.Index(x, y));
      }
    }
    const double psnr = ColouredPsnr(r, capture.Truth(pose));
    std::printf("near plane, %s: coverage differs from ray casting at %d of %d px; %.1f dB over "
                "%zu coloured px\n",
                view.what, mismatches, k.width * k.height, psnr,
                CountState(r, PixelState::kColoured));
    EXPECT_LE(mismatches, 2) << view.what;
    EXPECT_GE(psnr, view.center.z < 0.01 ? 25.0 : 30.0) << view.what;  // 1e-4 up: all grazing
  }
}

// Degenerate proxies for the rectangle [-1, 1] x [-0.75, 0.75] of the plane z = 0 (normal +z),
// photographed from six cameras in front of it.
Capture RectangleCapture(const TriangleMesh& mesh) {
  Capture capture;
  capture.mesh = mesh;
  capture.camera = stability::PinholeCamera(96, 72, 80.0);
  capture.texture_scale = 0.3;
  for (int i = 0; i < 6; ++i) {
    const double a = 2.0 * M_PI * i / 6;
    const glm::dvec3 c(1.2 * std::cos(a), 1.2 * std::sin(a), 3.5);
    capture.poses.push_back(LookAt(c, {0, 0, 0}, {0, 1, 0}));
  }
  capture.Photograph();
  return capture;
}

TriangleMesh CleanRectangle() {
  TriangleMesh mesh;
  mesh.vertices = {{-1, -0.75, 0}, {1, -0.75, 0}, {1, 0.75, 0}, {-1, 0.75, 0}};
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  return mesh;
}

// Every face with its own three vertices (an unwelded mesh, as some exporters write).
TriangleMesh Unwelded(const TriangleMesh& mesh) {
  TriangleMesh out;
  for (const auto& f : mesh.faces) {
    const uint32_t base = static_cast<uint32_t>(out.vertices.size());
    for (uint32_t v : f) out.vertices.push_back(mesh.vertices[v]);
    out.faces.push_back({base, base + 1, base + 2});
  }
  return out;
}

// Renders `mesh`'s capture at a novel view and compares with the clean rectangle's truth.
void ExpectLikeTheCleanRectangle(const TriangleMesh& mesh, const char* what) {
  const Capture clean = RectangleCapture(CleanRectangle());
  const Capture capture = RectangleCapture(mesh);
  RenderOptions options;
  options.fill_holes = false;
  const Rigid3d pose = LookAt({0.4, -0.3, 3.0}, {0.05, 0.0, 0.0}, {0, 1, 0});
  const RenderResult reference = MakeRenderer(clean, options).Render(clean.intrinsics(), pose);
  const RenderResult r = MakeRenderer(capture, options).Render(capture.intrinsics(), pose);
  ASSERT_TRUE(AllFinite(r)) << what;
  int coverage_mismatches = 0;
  for (size_t i = 0; i < r.state.size(); ++i) {
    coverage_mismatches += r.gbuffer.Covered(i) != reference.gbuffer.Covered(i);
  }
  const double psnr = ColouredPsnr(r, clean.Truth(pose));
  const double between = PsnrBetween(r, reference);
  std::printf("%s: %d coverage mismatches, %zu holes, %.1f dB vs truth, %.1f dB vs the clean "
              "proxy's render\n",
              what, coverage_mismatches, CountState(r, PixelState::kHole), psnr, between);
  EXPECT_EQ(coverage_mismatches, 0) << what;
  EXPECT_EQ(CountState(r, PixelState::kHole), CountState(reference, PixelState::kHole)) << what;
  EXPECT_GE(psnr, 30.0) << what;
  EXPECT_GE(between, 40.0) << what;
}

TEST(StabilityRender, ZeroAreaAndSliverFaces) {
  TriangleMesh mesh;
  // a b c d the corners; m on the bottom edge, lifted by 1e-7 (a sliver a-b-m); e the exact
  // midpoint of a-b (a zero-area face a-e-b); plus a face with a repeated index.
  mesh.vertices = {{-1, -0.75, 0}, {1, -0.75, 0},        {1, 0.75, 0},
                   {-1, 0.75, 0},  {0.2, -0.75 + 1e-7, 0}, {0.0, -0.75, 0}};
  mesh.faces = {{0, 1, 4}, {4, 1, 2}, {4, 2, 3}, {0, 4, 3}, {0, 5, 1}, {1, 1, 2}, {2, 3, 3}};
  ExpectLikeTheCleanRectangle(mesh, "zero-area and sliver faces");
}

TEST(StabilityRender, DuplicatedVertices) {
  ExpectLikeTheCleanRectangle(Unwelded(CleanRectangle()), "duplicated vertices (2 faces)");
  TriangleMesh grid = GridPlane(-1.0, 1.0, -0.75, 0.75, 16, 12);
  ExpectLikeTheCleanRectangle(Unwelded(grid), "duplicated vertices (384-face grid)");
}

TEST(StabilityRender, TJunctions) {
  // Left half one quad; right half 3 x 3 quads whose vertices split the shared edge at x = 0.
  TriangleMesh mesh = GridPlane(0.0, 1.0, -0.75, 0.75, 3, 3);
  const uint32_t base = static_cast<uint32_t>(mesh.vertices.size());
  mesh.vertices.push_back({-1, -0.75, 0});
  mesh.vertices.push_back({0, -0.75, 0});
  mesh.vertices.push_back({0, 0.75, 0});
  mesh.vertices.push_back({-1, 0.75, 0});
  mesh.faces.push_back({base, base + 1, base + 2});
  mesh.faces.push_back({base, base + 2, base + 3});
  ExpectLikeTheCleanRectangle(mesh, "T-junctions");
}

TEST(StabilityRender, OneFaceMesh) {
  TriangleMesh mesh;
  mesh.vertices = {{-1, -0.75, 0}, {1, -0.75, 0}, {0.2, 0.75, 0}};
  mesh.faces = {{0, 1, 2}};
  const Capture capture = RectangleCapture(mesh);
  const Capture clean = RectangleCapture(CleanRectangle());
  const Rigid3d pose = LookAt({0.4, -0.3, 3.0}, {0.05, 0.0, 0.0}, {0, 1, 0});
  const RenderResult r = MakeRenderer(capture).Render(capture.intrinsics(), pose);
  const RenderResult reference = MakeRenderer(clean).Render(clean.intrinsics(), pose);
  ASSERT_TRUE(AllFinite(r));
  const double psnr = ColouredPsnr(r, capture.Truth(pose));
  const double between = PsnrBetween(r, reference);
  std::printf("one-face mesh: %.1f dB vs truth, %.1f dB vs the rectangle's render, over %zu px "
              "(%zu filled, %zu holes)\n",
              psnr, between, CountState(r, PixelState::kColoured),
              CountState(r, PixelState::kFilled), CountState(r, PixelState::kHole));
  EXPECT_GT(CountState(r, PixelState::kColoured), 500u);
  EXPECT_EQ(CountState(r, PixelState::kHole), 0u);
  EXPECT_EQ(CountState(r, PixelState::kColoured) + CountState(r, PixelState::kFilled),
            r.gbuffer.CoveredCount());
  EXPECT_LE(CountState(r, PixelState::kFilled), 5u);  // the tip's last pixels, feathered to 0
  EXPECT_GE(psnr, 25.0);  // point-sampled truth at 96 x 72; the feather at the tips differs from
                          // the rectangle's (the triangle's own silhouette), hence no 40 dB here
}

TEST(StabilityRender, CameraSeeingOnlyBackFaces) {
  // Photos in front, the virtual camera behind: every surface pixel is a hole, reported as such
  // (alpha 0, colour 0) even with hole filling on, since no face has a coloured pixel.
  const Capture capture = RectangleCapture(CleanRectangle());
  const Rigid3d behind = LookAt({0.3, 0.2, -3.0}, {0, 0, 0}, {0, 1, 0});
  const RenderResult r = MakeRenderer(capture).Render(capture.intrinsics(), behind);
  ASSERT_TRUE(AllFinite(r));
  std::printf("back faces only, photos in front: %zu of %zu surface px holes\n",
              CountState(r, PixelState::kHole), r.gbuffer.CoveredCount());
  EXPECT_GT(r.gbuffer.CoveredCount(), 1000u);
  EXPECT_EQ(CountState(r, PixelState::kHole), r.gbuffer.CoveredCount());
  for (size_t i = 0; i < r.state.size(); ++i) {
    EXPECT_EQ(r.color.data[4 * i + 3], 0.0f);
    EXPECT_EQ(r.total_weight[i], 0.0f);
  }
  // Photos behind too: the back side is rendered like any other.
  Capture back = capture;
  for (Rigid3d& pose : back.poses) {
    const glm::dvec3 c = pose.Inverse().translation;
    pose = LookAt({c.x, c.y, -c.z}, {0, 0, 0}, {0, 1, 0});
  }
  back.Photograph();
  const RenderResult seen = MakeRenderer(back).Render(back.intrinsics(), behind);
  const double psnr = ColouredPsnr(seen, back.Truth(behind));
  std::printf("back faces only, photos behind too: %.1f dB, %zu holes\n", psnr,
              CountState(seen, PixelState::kHole));
  EXPECT_EQ(CountState(seen, PixelState::kColoured), seen.gbuffer.CoveredCount());
  EXPECT_GE(psnr, 30.0);
}

// Each photo's validity: 0 where it sees the surface within `radius` of `centre` (world).
std::vector<FloatImage> MaskAround(const Capture& capture, const glm::dvec3& center,
                                   double radius) {
  const LocalFrame frame = LocalFrameFor(capture.mesh);
  const LocalMesh local = LocalMesh::Make(capture.mesh, frame);
  std::vector<FloatImage> masks;
  for (const Rigid3d& pose : capture.poses) {
    const GBuffer g = Rasterize(local, ViewCamera::Make(capture.intrinsics(), pose, frame),
                                GBufferContents::kFull);
    FloatImage mask(g.width, g.height, 1, 1.0f);
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        const size_t i = g.Index(x, y);
        if (g.Covered(i) &&
            glm::length(glm::dvec3(g.position[i]) + frame.origin - center) < radius) {
          mask.at(x, y) = 0.0f;
        }
      }
    }
    masks.push_back(std::move(mask));
  }
  return masks;
}

TEST(StabilityRender, AllPhotosMaskedAtAPixelGiveAHole) {
  const Capture capture = BoxCapture();
  const glm::dvec3 center(0.0, -0.7, 0.0);  // the middle of the box's top face
  // The photos see the top face at ~80 degrees, where one pixel spans ~0.35 across it.
  const double radius = 0.75;
  const std::vector<FloatImage> masks = MaskAround(capture, center, radius);
  const Rigid3d pose = LookAt({0.3, -5.0, 0.6}, {0, 0, 0}, {0, 0, -1});  // from above
  for (const bool fill : {false, true}) {
    RenderOptions options;
    options.fill_holes = fill;
    options.fill_limit = 1.0;  // every hole, however deep
    const Renderer renderer =
        MakeRenderer(capture.mesh, capture.camera, capture.poses, capture.photos, options, &masks);
    const RenderResult r = renderer.Render(capture.intrinsics(), pose);
    ASSERT_TRUE(AllFinite(r));
    size_t inside = 0, inside_ok = 0, outside = 0, outside_coloured = 0;
    for (size_t i = 0; i < r.state.size(); ++i) {
      if (!r.gbuffer.Covered(i)) continue;
      const double d =
          glm::length(glm::dvec3(r.gbuffer.position[i]) + renderer.frame().origin - center);
      // Well inside the mask: a photo seeing the face more obliquely samples a
      // coarser mip level, whose feather reaches a level texel into the mask (from the unmasked
      // side only: texels are premultiplied, nothing masked leaks).
      if (d < radius - 0.5) {
        ++inside;
        const bool ok = fill ? (r.state[i] == PixelState::kFilled && r.color.data[4 * i + 3] == 1.0f)
                             : (r.state[i] == PixelState::kHole && r.color.data[4 * i + 3] == 0.0f &&
                                r.total_weight[i] == 0.0f);
        inside_ok += ok;
      } else if (d > radius + 0.3 && std::abs(r.gbuffer.position[i].y + 0.7f) < 1e-4f) {
        ++outside;
        outside_coloured += r.state[i] == PixelState::kColoured;
      }
    }
    std::printf("masked in every photo (fill %s): %zu of %zu masked px %s; %zu of %zu unmasked "
                "top-face px coloured\n",
                fill ? "on" : "off", inside_ok, inside, fill ? "filled" : "holes (alpha 0)",
                outside_coloured, outside);
    EXPECT_GT(inside, 50u);
    EXPECT_EQ(inside_ok, inside);
    EXPECT_EQ(outside_coloured, outside);
  }
}

TEST(StabilityRender, AllPhotosEquallyFitBlendEqually) {
  // Three copies of one photo: every pixel has three exactly equal penalties, so with k = 2 the
  // (k+1)-th penalty, ULR's threshold, equals the k best ones.
  const Capture one = BoxCapture();
  Capture copies = one;
  copies.poses.assign(3, one.poses[0]);
  copies.photos.assign(3, one.photos[0]);
  for (const int k : {1, 2}) {
    RenderOptions options;
    options.k = k;
    options.fill_holes = false;
    const Renderer single = MakeRenderer(one.mesh, one.camera, {one.poses[0]}, {one.photos[0]},
                                         options);
    const Renderer triple = MakeRenderer(copies, options);
    for (const Rigid3d& pose : {BoxHeldoutPose(), one.poses[0]}) {
      const RenderResult expected = single.Render(one.intrinsics(), pose);
      const RenderResult r = triple.Render(one.intrinsics(), pose);
      ASSERT_TRUE(AllFinite(r));
      float worst = 0.0f;
      size_t missing = 0;
      for (size_t i = 0; i < r.state.size(); ++i) {
        if (expected.state[i] != PixelState::kColoured) continue;
        missing += r.state[i] != PixelState::kColoured;
        for (int c = 0; c < 4; ++c) {
          worst = std::max(worst, std::abs(r.color.data[4 * i + c] - expected.color.data[4 * i + c]));
        }
      }
      std::printf("three equally fit photos, k = %d: %zu of %zu px lost, largest colour "
                  "difference %.2g\n",
                  k, missing, CountState(expected, PixelState::kColoured), worst);
      EXPECT_GT(CountState(expected, PixelState::kColoured), 500u);
      EXPECT_EQ(missing, 0u);
      EXPECT_LE(worst, 1e-5f);
    }
  }
}

TEST(StabilityRender, OnePhotoOnly) {
  const Capture capture = BoxCapture();
  for (const int k : {1, 4}) {
    RenderOptions options;
    options.k = k;
    const Renderer renderer =
        MakeRenderer(capture.mesh, capture.camera, {capture.poses[0]}, {capture.photos[0]}, options);
    const Rigid3d pose = testing::RingOfCameras(1, 4.8, -1.3, 0.15)[0];
    const RenderResult r = renderer.Render(capture.intrinsics(), pose);
    ASSERT_TRUE(AllFinite(r));
    const double psnr = ColouredPsnr(r, capture.Truth(pose));
    std::printf("one photo, k = %d: %.1f dB over %zu coloured px (%zu filled)\n", k, psnr,
                CountState(r, PixelState::kColoured), CountState(r, PixelState::kFilled));
    EXPECT_GT(CountState(r, PixelState::kColoured), 1000u);
    EXPECT_GE(psnr, 25.0);
    for (size_t i = 0; i < r.state.size(); ++i) {
      if (r.state[i] == PixelState::kColoured) {
        EXPECT_EQ(r.top_source[i], 0);
      }
    }
  }
}

TEST(StabilityRender, KLargerThanTheVisiblePhotos) {
  const Capture capture = BoxCapture();
  RenderOptions options;
  options.fill_holes = false;
  options.k = static_cast<int>(capture.poses.size());
  const Renderer all = MakeRenderer(capture, options);
  options.k = 64;
  const Renderer many = MakeRenderer(capture, options);
  // From below: the box's bottom face, which no photo sees, must come out as holes.
  for (const Rigid3d& pose : {BoxHeldoutPose(), LookAt({0.5, 4.0, 3.0}, {0, 0, 0}, {0, -1, 0})}) {
    const RenderResult expected = all.Render(capture.intrinsics(), pose);
    const RenderResult r = many.Render(capture.intrinsics(), pose);
    ASSERT_TRUE(AllFinite(r));
    float worst = 0.0f;
    size_t bottom = 0, bottom_holes = 0, other_photos = 0;
    for (size_t i = 0; i < r.state.size(); ++i) {
      for (int c = 0; c < 4; ++c) {
        worst = std::max(worst, std::abs(r.color.data[4 * i + c] - expected.color.data[4 * i + c]));
      }
      other_photos += r.contributors[i] != expected.contributors[i] || r.state[i] != expected.state[i];
      if (r.gbuffer.Covered(i) && std::abs(r.gbuffer.position[i].y - 0.7f) < 1e-4f) {
        ++bottom;
        bottom_holes += r.state[i] == PixelState::kHole && r.color.data[4 * i + 3] == 0.0f &&
                        r.total_weight[i] == 0.0f;
      }
    }
    std::printf("k = 64 with %zu photos: largest difference to k = %zu %.2g, %zu px blend other "
                "photos; %zu coloured; unseen bottom face %zu of %zu px holes\n",
                capture.poses.size(), capture.poses.size(), worst, other_photos,
                CountState(r, PixelState::kColoured), bottom_holes, bottom);
    // Short of k+1 photos, every photo that sees a pixel blends, for any k; the threshold grows
    // with k (SlotThreshold), so the weights differ a little, approaching 1 / D.
    EXPECT_EQ(other_photos, 0u);
    EXPECT_LT(worst, 0.1f);
    EXPECT_GT(CountState(r, PixelState::kColoured), 300u);
    EXPECT_EQ(bottom_holes, bottom);
  }
}

}  // namespace
}  // namespace vdtm
