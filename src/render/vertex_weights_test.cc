#include "render/vertex_weights.h"

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "render/render_test_util.h"
#include "render/renderer.h"

namespace vdtm {
namespace {

using testing::BoxScene;
using testing::RenderPhoto;
using testing::RingOfCameras;

constexpr WeightMode kCheaperModes[] = {WeightMode::kVertex, WeightMode::kFace,
                                        WeightMode::kSubdivided};
const char* Name(WeightMode mode) {
  switch (mode) {
    case WeightMode::kPixel: return "pixel";
    case WeightMode::kVertex: return "vertex";
    case WeightMode::kFace: return "face";
    case WeightMode::kSubdivided: return "subdivided";
  }
  return "?";
}

TEST(VertexWeights, EveryModeReproducesThePhotoAtASourceCamera) {
  // Epipole consistency (thesis §6.7 keeps it): the coincident photo has penalty ~0 at every
  // evaluation point, so its weight is ~1 wherever the pixels interpolate. Also with the other
  // cheaper options: no mip pyramid, a pre-selection cap below the photo count.
  const BoxScene scene;
  for (WeightMode mode : kCheaperModes) {
    for (int variant = 0; variant < 2; ++variant) {
      RenderOptions options;
      options.weights = mode;
      if (variant == 1) {
        options.source.mipmaps = false;
        options.preselect = 4;
      }
      const Renderer renderer = scene.MakeRenderer(options);
      for (size_t i = 0; i < scene.poses.size(); i += 3) {
        const RenderResult r = renderer.Render(scene.k, scene.poses[i]);
        const double psnr = BoxScene::CoveredPsnr(r, scene.photos[i]);
        EXPECT_GE(psnr, 45.0) << Name(mode) << " variant " << variant << " photo " << i;
        size_t holes = 0;
        for (PixelState s : r.state) holes += s == PixelState::kHole || s == PixelState::kFilled;
        EXPECT_EQ(holes, 0u) << Name(mode);
      }
    }
  }
}

TEST(VertexWeights, HalfResolutionDepthMapsCostNoMoreThanInTheExactMode) {
  // Coarser depth maps reject some pixels of grazing faces in the coincident photo itself (the
  // exact mode then reproduces the photo at ~40 dB, not ~120): the cheaper weightings must lose
  // no more than that.
  const BoxScene scene;
  for (WeightMode mode : {WeightMode::kPixel, WeightMode::kVertex, WeightMode::kFace,
                          WeightMode::kSubdivided}) {
    RenderOptions options;
    options.weights = mode;
    options.source.depth_map_scale = 0.5;
    const Renderer renderer = scene.MakeRenderer(options);
    RenderOptions exact_options = options;
    exact_options.weights = WeightMode::kPixel;
    const Renderer exact = scene.MakeRenderer(exact_options);
    for (size_t i = 0; i < scene.poses.size(); i += 6) {
      const double psnr = BoxScene::CoveredPsnr(renderer.Render(scene.k, scene.poses[i]), scene.photos[i]);
      const double reference =
          BoxScene::CoveredPsnr(exact.Render(scene.k, scene.poses[i]), scene.photos[i]);
      if (i == 0) std::printf("depth scale 0.5, weights %-10s at photo 0: %.2f dB\n", Name(mode), psnr);
      EXPECT_GE(psnr, std::min(45.0, reference - 1.0)) << Name(mode) << " photo " << i;
    }
  }
}

TEST(VertexWeights, NovelViewsStayCloseToTheExactWeights) {
  // The proxy is exact here, so every mode should predict the truth well; the interpolated
  // weights differ from the exact ones only in how photos are mixed.
  const BoxScene scene;
  const std::vector<Rigid3d> novel = RingOfCameras(5, 4.5, -1.0, 0.21);
  double exact = 0.0;
  for (WeightMode mode : {WeightMode::kPixel, WeightMode::kVertex, WeightMode::kFace,
                          WeightMode::kSubdivided}) {
    RenderOptions options;
    options.weights = mode;
    options.source.mipmaps = false;  // the truth is point-sampled (see renderer_test.cc)
    const Renderer renderer = scene.MakeRenderer(options);
    double mean = 0.0;
    for (const Rigid3d& pose : novel) {
      const FloatImage truth = RenderPhoto(scene.mesh, scene.k, pose, testing::kBoxTextureScale);
      mean += BoxScene::CoveredPsnr(renderer.Render(scene.k, pose), truth) / novel.size();
    }
    std::printf("weights %-10s mean PSNR on novel views %.2f dB\n", Name(mode), mean);
    if (mode == WeightMode::kPixel) exact = mean;
    EXPECT_GE(mean, 30.0) << Name(mode);
    EXPECT_GE(mean, exact - 1.0) << Name(mode);
  }
}

TEST(VertexWeights, OneSubdivisionIsThePerVertexMode) {
  const BoxScene scene;
  RenderOptions vertex, subdivided;
  vertex.weights = WeightMode::kVertex;
  subdivided.weights = WeightMode::kSubdivided;
  subdivided.subdivide = 1;
  const Rigid3d pose = RingOfCameras(1, 4.0, -2.0, 0.4)[0];
  const RenderResult a = scene.MakeRenderer(vertex).Render(scene.k, pose);
  const RenderResult b = scene.MakeRenderer(subdivided).Render(scene.k, pose);
  EXPECT_EQ(a.color.data, b.color.data);
}

TEST(VertexWeights, OutputIsDeterministicWhateverTheThreadCount) {
  const BoxScene scene;
  const Rigid3d pose = RingOfCameras(1, 4.0, -2.0, 0.4)[0];
  for (WeightMode mode : kCheaperModes) {
    RenderOptions options;
    options.weights = mode;
    RenderResult a, b;
    {
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      a = scene.MakeRenderer(options).Render(scene.k, pose);
    }
    b = scene.MakeRenderer(options).Render(scene.k, pose);
    EXPECT_EQ(a.color.data, b.color.data) << Name(mode);
    EXPECT_EQ(a.top_source, b.top_source) << Name(mode);
  }
}

TEST(VertexWeights, PointsOfSeenFacesCarryNormalisedWeights) {
  const BoxScene scene;
  RenderOptions options;
  options.weights = WeightMode::kSubdivided;
  options.subdivide = 3;
  const Renderer renderer = scene.MakeRenderer(options);
  const Rigid3d pose = scene.poses[5];
  const ViewCamera view = ViewCamera::Make(scene.k, pose, renderer.frame());
  const GBuffer g = Rasterize(renderer.mesh(), view, GBufferContents::kFull);
  std::vector<Candidate> candidates;
  for (size_t s = 0; s < renderer.sources().size(); ++s) {
    candidates.push_back(MakeCandidate(renderer.sources()[s], static_cast<int32_t>(s), options));
  }
  const InterpolatedWeights table =
      InterpolatedWeights::Build(candidates, renderer.mesh(), g, view.center, options);
  ASSERT_EQ(table.points_per_face(), 10);
  int seen = 0;
  for (size_t f = 0; f < renderer.mesh().faces.size(); ++f) {
    bool in_frame = false;
    for (int32_t id : g.face_id) in_frame |= id == static_cast<int32_t>(f);
    const WeightEntry* first = table.At(static_cast<int32_t>(f), 0);
    EXPECT_EQ(first != nullptr, in_frame) << "face " << f;
    if (first == nullptr) continue;
    ++seen;
    for (int point = 0; point < table.points_per_face(); ++point) {
      const WeightEntry* e = table.At(static_cast<int32_t>(f), point);
      float total = 0.0f;
      for (int j = 0; j < options.k; ++j) total += e[j].candidate >= 0 ? e[j].weight : 0.0f;
      EXPECT_NEAR(total, 1.0f, 1e-5f);
      // The virtual camera is photo 5's: it dominates every point of every face it sees.
      EXPECT_EQ(e[0].candidate, 5);
      EXPECT_GT(e[0].weight, 0.999f);
    }
  }
  EXPECT_GE(seen, 2);
}

}  // namespace
}  // namespace vdtm
