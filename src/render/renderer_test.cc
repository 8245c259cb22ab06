#include "render/renderer.h"

#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "render/camera_warp.h"
#include "render/fitness.h"
#include "render/camera_view.h"
#include "render/render_test_util.h"

namespace vdtm {
namespace {

using testing::MakeBox;
using testing::PsnrSrgb;
using testing::RenderPhoto;
using testing::RingOfCameras;

using testing::BoxScene;

constexpr int kW = testing::kBoxPhotoW, kH = testing::kBoxPhotoH;
constexpr double kTextureScale = testing::kBoxTextureScale;

TEST(Fitness, ThesisPenaltyMatchesSinOverCos) {
  const glm::vec3 normal(0, 0, -1);
  const glm::vec3 virtual_ray = glm::normalize(glm::vec3(0.0f, 0.0f, 1.0f));
  const float a = 0.3f;  // source 0.3 rad off the virtual ray, which is along the normal
  const glm::vec3 d(std::sin(a) * 2.0f, 0.0f, std::cos(a) * 2.0f);
  EXPECT_NEAR(FitnessPenalty(FitnessMetric::kThesis, d, virtual_ray, normal),
              std::sin(a) / std::cos(a), 1e-6);
  EXPECT_NEAR(FitnessPenalty(FitnessMetric::kAngle, d, virtual_ray, normal), a, 1e-6);
  EXPECT_LT(FitnessPenalty(FitnessMetric::kThesis, 3.0f * virtual_ray, virtual_ray, normal), 1e-6f);
}

TEST(Fitness, UlrWeightsFallToZeroAtTheThreshold) {
  EXPECT_EQ(UlrWeight(0.5f, 0.5f, 1e-6f), 0.0f);
  EXPECT_NEAR(UlrWeight(0.25f, 0.5f, 1e-6f), 2.0f, 1e-6f);
  EXPECT_NEAR(UlrWeight(0.0f, 0.5f, 1e-6f), 1e6f, 1.0f);
  // Continuity: just inside the threshold the weight is tiny.
  EXPECT_LT(UlrWeight(0.4999f, 0.5f, 1e-6f), 1e-3f);
}

TEST(Renderer, EpipoleConsistencyReproducesEachPhoto) {
  // Thesis/ULR invariant: a virtual camera on a source camera returns that photograph.
  const BoxScene scene;
  const Renderer renderer = scene.MakeRenderer();
  for (size_t i = 0; i < scene.poses.size(); ++i) {
    const RenderResult r = renderer.Render(scene.k, scene.poses[i]);
    const double psnr = PsnrSrgb(r.color, scene.photos[i], [&](int x, int y) {
      return r.gbuffer.Covered(r.gbuffer.Index(x, y));
    });
    EXPECT_GE(psnr, 45.0) << "photo " << i;
    if (i == 0) std::printf("epipole consistency, photo 0: %.1f dB\n", psnr);
    size_t holes = 0;
    for (PixelState s : r.state) holes += s == PixelState::kHole || s == PixelState::kFilled;
    EXPECT_EQ(holes, 0u);
  }
}

TEST(Renderer, NovelViewBetweenPhotosMatchesTheTruth) {
  // The truth here is point-sampled (aliased), so compare with point-like bilinear sampling;
  // the mip pyramid is scored against supersampled truth in tests/render_integration_test.cc.
  const BoxScene scene;
  RenderOptions options;
  options.source.mipmaps = false;
  const Renderer renderer = scene.MakeRenderer(options);
  const std::vector<Rigid3d> novel = RingOfCameras(5, 4.5, -1.0, 0.21);
  for (const Rigid3d& pose : novel) {
    const FloatImage truth = RenderPhoto(scene.mesh, scene.k, pose, kTextureScale);
    const RenderResult r = renderer.Render(scene.k, pose);
    const double psnr = PsnrSrgb(r.color, truth, [&](int x, int y) {
      return r.gbuffer.Covered(r.gbuffer.Index(x, y));
    });
    EXPECT_GE(psnr, 30.0);
  }
}

TEST(Renderer, LeavingAPhotoOutStillPredictsIt) {
  const BoxScene scene;
  const Renderer renderer = scene.MakeRenderer();
  std::vector<bool> enabled(scene.poses.size(), true);
  enabled[3] = false;
  const RenderResult r = renderer.Render(scene.k, scene.poses[3], enabled);
  for (int32_t top : r.top_source) EXPECT_NE(top, 3);
  const double psnr = PsnrSrgb(r.color, scene.photos[3], [&](int x, int y) {
    return r.gbuffer.Covered(r.gbuffer.Index(x, y));
  });
  EXPECT_GE(psnr, 28.0);
  EXPECT_LT(psnr, 45.0);  // not the photo itself
}

TEST(Renderer, OutputIsDeterministicWhateverTheThreadCount) {
  const BoxScene scene;
  const Rigid3d pose = RingOfCameras(1, 4.0, -2.0, 0.4)[0];
  RenderResult a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = scene.MakeRenderer().Render(scene.k, pose);
  }
  b = scene.MakeRenderer().Render(scene.k, pose);
  EXPECT_EQ(a.color.data, b.color.data);
}

TEST(Renderer, ViewDependentBeatsTheBaselinesWhenTheProxyIsRough) {
  // The real surface is a box 8% larger than the proxy, with a view-dependent highlight: the
  // situation the method exists for (thesis §6.3). Ground truth comes from the real surface.
  BoxScene scene;
  const TriangleMesh truth_mesh = MakeBox({-1.08, -0.756, -0.864}, {1.08, 0.756, 0.864});
  for (size_t i = 0; i < scene.poses.size(); ++i) {
    scene.photos[i] = RenderPhoto(truth_mesh, scene.k, scene.poses[i], kTextureScale, 0.3f);
  }
  const std::vector<Rigid3d> novel = RingOfCameras(6, 4.8, -1.2, 0.25);
  double score[4] = {0, 0, 0, 0};
  const BlendMode modes[4] = {BlendMode::kViewDependent, BlendMode::kNearestPhoto,
                              BlendMode::kBestPerFace, BlendMode::kAverage};
  for (int m = 0; m < 4; ++m) {
    RenderOptions options;
    options.blend = modes[m];
    const Renderer renderer = scene.MakeRenderer(options);
    for (const Rigid3d& pose : novel) {
      const FloatImage truth = RenderPhoto(truth_mesh, scene.k, pose, kTextureScale, 0.3f);
      const RenderResult r = renderer.Render(scene.k, pose);
      score[m] += PsnrSrgb(r.color, truth, [&](int x, int y) {
                    return r.gbuffer.Covered(r.gbuffer.Index(x, y));
                  }) / novel.size();
    }
  }
  std::printf("mean PSNR: vdtm %.2f, nearest %.2f, best per face %.2f, average %.2f dB\n",
              score[0], score[1], score[2], score[3]);
  EXPECT_GT(score[0], score[1]);
  EXPECT_GT(score[0], score[2]);
  EXPECT_GT(score[0], score[3]);
}

TEST(Renderer, MaskedOccluderNeverReachesTheSurface) {
  // Photos contain a pole in front of the box that the proxy lacks; masks mark it. Rendering
  // from elsewhere must show the box's texture there, not the pole's colour.
  const BoxScene scene;
  TriangleMesh with_pole = scene.mesh;
  const TriangleMesh pole = MakeBox({-0.15, -0.7, -1.8}, {0.15, 0.7, -1.5});
  const uint32_t base = static_cast<uint32_t>(with_pole.vertices.size());
  for (const auto& v : pole.vertices) with_pole.vertices.push_back(v);
  for (const auto& f : pole.faces) with_pole.faces.push_back({f[0] + base, f[1] + base, f[2] + base});
  const LocalFrame frame = LocalFrameFor(with_pole);
  const LocalMesh local = LocalMesh::Make(with_pole, frame);
  const uint32_t first_pole_face = static_cast<uint32_t>(scene.mesh.faces.size());

  std::vector<FloatImage> photos, masks;
  for (const Rigid3d& pose : scene.poses) {
    FloatImage photo = RenderPhoto(with_pole, scene.k, pose, kTextureScale);
    const GBuffer g = Rasterize(local, ViewCamera::Make(scene.k, pose, frame),
                                GBufferContents::kDepthAndFace);
    FloatImage mask(kW, kH, 1, 1.0f);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const int32_t f = g.face_id[g.Index(x, y)];
        if (f != kNoFace && static_cast<uint32_t>(f) >= first_pole_face) {
          mask.at(x, y) = 0.0f;
          for (int c = 0; c < 3; ++c) photo.at(x, y, c) = c == 0 ? 1.0f : 0.0f;  // pure red pole
        }
      }
    }
    photos.push_back(photo);
    masks.push_back(mask);
  }
  Renderer renderer(scene.mesh, RenderOptions{});
  for (size_t i = 0; i < scene.poses.size(); ++i) {
    renderer.AddSource("p", scene.camera, scene.poses[i], photos[i], &masks[i]);
  }
  const Rigid3d pose = LookAt({0.3, -1.0, -4.5}, {0, 0, 0}, {0, -1, 0});
  const RenderResult r = renderer.Render(scene.k, pose);
  const FloatImage truth = RenderPhoto(scene.mesh, scene.k, pose, kTextureScale);
  int red = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      if (r.color.at(x, y, 3) == 0.0f) continue;
      if (r.color.at(x, y, 0) > 0.95f && r.color.at(x, y, 1) < 0.05f) ++red;
    }
  }
  EXPECT_EQ(red, 0);
  EXPECT_GE(PsnrSrgb(r.color, truth, [&](int x, int y) { return r.color.at(x, y, 3) > 0.0f; }),
            28.0);
}

TEST(Renderer, GeoRegisteredSceneRendersLikeTheOriginal) {
  const BoxScene scene;
  const glm::dvec3 offset(612345.5, 5123456.25, 201.0);
  TriangleMesh far = scene.mesh;
  for (auto& v : far.vertices) v += offset;
  Renderer renderer(far, RenderOptions{});
  for (size_t i = 0; i < scene.poses.size(); ++i) {
    Rigid3d pose = scene.poses[i];
    pose.translation -= pose.rotation * offset;
    renderer.AddSource("p", scene.camera, pose, scene.photos[i], nullptr);
  }
  const Rigid3d novel = RingOfCameras(1, 4.5, -1.0, 0.21)[0];
  Rigid3d novel_far = novel;
  novel_far.translation -= novel.rotation * offset;
  const RenderResult a = scene.MakeRenderer().Render(scene.k, novel);
  const RenderResult b = renderer.Render(scene.k, novel_far);
  EXPECT_GE(PsnrSrgb(a.color, b.color, [&](int x, int y) {
              return a.color.at(x, y, 3) > 0.0f && b.color.at(x, y, 3) > 0.0f;
            }),
            50.0);
}

TEST(Renderer, DistortedPhotosAreResampledThroughTheirModel) {
  // SIMPLE_RADIAL photos (barrel distortion, ~6 px at the corners): made by rendering the ideal
  // pinhole canvas and resampling it into the camera. Rendering at a source camera must give
  // the distorted photo back, two bilinear resamplings apart (undistortion through
  // Camera::ImageFromCam, output through Camera::CamFromImage).
  const BoxScene scene;
  Camera radial = scene.camera;
  radial.model = CameraModelId::kSimpleRadial;
  radial.params = {150.0, kW / 2.0, kH / 2.0, -0.08};
  const DistortedOutputPlan plan = PlanDistortedOutput(radial);
  std::vector<FloatImage> photos;
  Renderer renderer(scene.mesh, RenderOptions{});
  for (const Rigid3d& pose : scene.poses) {
    const FloatImage canvas = RenderPhoto(scene.mesh, plan.canvas, pose, kTextureScale);
    photos.push_back(ResampleToCamera(canvas, plan));
  }
  for (size_t i = 0; i < scene.poses.size(); ++i) {
    renderer.AddSource("p", radial, scene.poses[i], photos[i], nullptr);
  }
  for (size_t i = 0; i < scene.poses.size(); i += 5) {
    const ViewRender view = RenderCameraView(renderer, radial, scene.poses[i], 0, 0);
    ASSERT_EQ(view.rgba.width, kW);
    // Compare away from the silhouette, where both images are fully covered.
    const double psnr = PsnrSrgb(view.rgba, photos[i], [&](int x, int y) {
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          const int xx = std::clamp(x + dx, 0, kW - 1), yy = std::clamp(y + dy, 0, kH - 1);
          if (view.rgba.at(xx, yy, 3) < 1.0f) return false;
        }
      }
      return true;
    });
    EXPECT_GE(psnr, 38.0) << "photo " << i;
  }
  // The views of one camera share its plan: the same images as planned afresh, one plan made.
  CameraViewPlans plans;
  const std::shared_ptr<const DistortedOutputPlan> first = plans.For(radial);
  EXPECT_EQ(first->map_x, plan.map_x);
  EXPECT_EQ(first->map_y, plan.map_y);
  for (size_t i = 0; i < scene.poses.size(); i += 5) {
    const ViewRender fresh = RenderCameraView(renderer, radial, scene.poses[i], 0, 0);
    const ViewRender shared = RenderCameraView(renderer, radial, scene.poses[i], 0, 0, {}, &plans);
    EXPECT_EQ(shared.rgba.data, fresh.rgba.data) << "photo " << i;
  }
  EXPECT_EQ(plans.For(radial), first);
  Camera other = radial;
  other.params[3] = -0.06;
  EXPECT_NE(plans.For(other), first);
  EXPECT_NE(plans.For(other)->map_x, plan.map_x);
}

TEST(HoleFill, FillsFromTheSameFaceFirst) {
  // Two faces side by side (left face 0 red, right face 1 blue); a hole inside face 0 touching
  // face 1 takes red only.
  const int w = 12, h = 6;
  FloatImage color(w, h, 4, 0.0f);
  std::vector<int32_t> faces(w * h);
  std::vector<PixelState> state(w * h, PixelState::kColoured);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      faces[y * w + x] = x < 6 ? 0 : 1;
      color.at(x, y, x < 6 ? 0 : 2) = 1.0f;
    }
  }
  for (int y = 1; y < 5; ++y) {
    for (int x = 3; x < 6; ++x) state[y * w + x] = PixelState::kHole;
  }
  FillHoles(faces, &color, &state);
  for (int y = 1; y < 5; ++y) {
    for (int x = 3; x < 6; ++x) {
      EXPECT_EQ(state[y * w + x], PixelState::kFilled);
      EXPECT_FLOAT_EQ(color.at(x, y, 0), 1.0f);
      EXPECT_FLOAT_EQ(color.at(x, y, 2), 0.0f);
    }
  }
}

TEST(HoleFill, CrossesFacesWhenTheFaceHasNoColour) {
  const int w = 6, h = 3;
  FloatImage color(w, h, 3, 0.0f);
  std::vector<int32_t> faces(w * h);
  std::vector<PixelState> state(w * h, PixelState::kColoured);
  for (int i = 0; i < w * h; ++i) {
    faces[i] = (i % w) < 3 ? 0 : 1;
    if (faces[i] == 1) state[i] = PixelState::kHole;
    else color.data[3 * i + 1] = 0.5f;
  }
  FillHoles(faces, &color, &state);
  for (int i = 0; i < w * h; ++i) {
    EXPECT_NE(state[i], PixelState::kHole);
    EXPECT_FLOAT_EQ(color.data[3 * i + 1], 0.5f);
  }
}

TEST(RenderOptions, ValidateExplainsTheProblem) {
  RenderOptions options;
  std::string why;
  EXPECT_TRUE(options.Validate(&why));
  options.k = 0;
  EXPECT_FALSE(options.Validate(&why));
  EXPECT_NE(why.find("k"), std::string::npos);
  options = RenderOptions{};
  options.source.feather_fraction = -1.0;
  EXPECT_FALSE(options.Validate(&why));
  EXPECT_NE(why.find("feather"), std::string::npos);
}

}  // namespace
}  // namespace vdtm
