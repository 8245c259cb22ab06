#include "render/preselect.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "render/render_test_util.h"
#include "render/renderer.h"

namespace vdtm {
namespace {

using testing::BoxScene;
using testing::RenderPhoto;
using testing::RingOfCameras;

TEST(Preselect, ACapOfAllPhotosIsBitIdenticalToNone) {
  const BoxScene scene;
  RenderOptions off, all;
  off.preselect = 0;
  all.preselect = static_cast<int>(scene.poses.size());
  const Renderer a = scene.MakeRenderer(off), b = scene.MakeRenderer(all);
  for (const Rigid3d& pose : RingOfCameras(3, 4.5, -1.0, 0.21)) {
    const RenderResult ra = a.Render(scene.k, pose), rb = b.Render(scene.k, pose);
    EXPECT_EQ(ra.color.data, rb.color.data);
    EXPECT_EQ(ra.total_weight, rb.total_weight);
    EXPECT_EQ(ra.top_source, rb.top_source);
  }
}

TEST(Preselect, TheDefaultCapStaysWithinATenthOfADecibelOfAllPhotos) {
  // 36 photos, of which the default cap (k = 4: 20) keeps 20 per frame.
  const BoxScene scene(36);
  RenderOptions off, preselect;
  off.preselect = 0;
  off.source.mipmaps = preselect.source.mipmaps = false;  // point-sampled truth
  ASSERT_EQ(preselect.PreselectCap(), 20);
  const Renderer a = scene.MakeRenderer(off), b = scene.MakeRenderer(preselect);
  double exact = 0.0, cheap = 0.0;
  const std::vector<Rigid3d> novel = RingOfCameras(4, 4.5, -1.0, 0.21);
  for (const Rigid3d& pose : novel) {
    const FloatImage truth = RenderPhoto(scene.mesh, scene.k, pose, testing::kBoxTextureScale);
    exact += BoxScene::CoveredPsnr(a.Render(scene.k, pose), truth) / novel.size();
    cheap += BoxScene::CoveredPsnr(b.Render(scene.k, pose), truth) / novel.size();
  }
  std::printf("held-out PSNR: all 36 photos %.3f dB, pre-selected (cap 20) %.3f dB\n", exact, cheap);
  EXPECT_GE(cheap, exact - 0.1);
}

TEST(Preselect, KeepsThePhotosFacingTheSeenSurface) {
  const BoxScene scene(24);
  RenderOptions options;
  const Renderer renderer = scene.MakeRenderer(options);
  const Rigid3d pose = scene.poses[6];  // the virtual camera is photo 6's
  const ViewCamera view = ViewCamera::Make(scene.k, pose, renderer.frame());
  const GBuffer g = Rasterize(renderer.mesh(), view, GBufferContents::kFull);
  std::vector<Candidate> candidates;
  for (size_t s = 0; s < renderer.sources().size(); ++s) {
    candidates.push_back(MakeCandidate(renderer.sources()[s], static_cast<int32_t>(s), options));
  }
  const std::vector<size_t> keep = PreselectCandidates(candidates, g, view.center, options, 6);
  ASSERT_EQ(keep.size(), 6u);
  for (size_t i = 1; i < keep.size(); ++i) EXPECT_LT(keep[i - 1], keep[i]);
  // Photo 6 and its ring neighbours see the surface from the virtual camera's direction; the
  // photos across the ring see only the back of the box.
  EXPECT_NE(std::find(keep.begin(), keep.end(), size_t{6}), keep.end());
  for (size_t j : keep) {
    const int ring_distance = std::min<int>(std::abs(static_cast<int>(j) - 6),
                                            24 - std::abs(static_cast<int>(j) - 6));
    EXPECT_LE(ring_distance, 6) << "photo " << j;
  }
  // A cap of all or none keeps everything.
  EXPECT_EQ(PreselectCandidates(candidates, g, view.center, options, 24).size(), 24u);
  EXPECT_EQ(PreselectCandidates(candidates, g, view.center, options, 0).size(), 24u);
}

TEST(Preselect, ResolvedCapFollowsK) {
  RenderOptions options;
  EXPECT_EQ(options.PreselectCap(), 20);
  options.k = 1;
  EXPECT_EQ(options.PreselectCap(), 16);
  options.k = 8;
  EXPECT_EQ(options.PreselectCap(), 36);
  options.preselect = 0;
  EXPECT_EQ(options.PreselectCap(), 0);
  options.preselect = 5;
  EXPECT_EQ(options.PreselectCap(), 5);
  std::string why;
  options.preselect = -2;
  EXPECT_FALSE(options.Validate(&why));
  EXPECT_NE(why.find("preselect"), std::string::npos);
}

}  // namespace
}  // namespace vdtm
