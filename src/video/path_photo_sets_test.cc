// Along a path, the frame's photos change without a pop: a frame blends the preselected sets of
// the frames around it, and where they agree it is the frame preselection alone gives.
#include "video/path_photo_sets.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "render/render_test_util.h"

namespace vdtm {
namespace {

constexpr int kWidth = 200, kHeight = 100;

// A sweep along x from -0.3 to 0.3 above the flat-colour wall's photos, looking down at it.
class Sweep : public CameraPath {
 public:
  PathPose At(double t) const override {
    const double x = -0.3 + 0.6 * t;
    PathPose pose;
    pose.cam_from_world = LookAt({x, -2.0, -9}, {x, 0, 0}, {0, -1, 0});
    pose.vertical_fov_deg = 2.0 * std::atan(50.0 / 90.0) * 180.0 / 3.14159265358979;
    return pose;
  }
  bool closed() const override { return false; }
};

// 15 photos 0.5 apart, each of one flat colour, and a cap of 4 at k = 2: the wall's pixels would
// use more photos than the cap keeps, so the kept set changes along the sweep (near x = 0 the
// 4th photo swaps sides), and a jump in a photo's weight is a jump in colour.
struct CappedWall {
  testing::FlatWall wall{15, 0.5, [](int i) {
                           return glm::vec3(0.1f + 0.05f * i, 0.85f - 0.05f * i, 0.3f + 0.2f * (i % 3));
                         }};
  RenderOptions Options(int cap) const {
    RenderOptions options;
    options.k = 2;
    options.preselect = cap;
    options.fill_holes = false;
    return options;
  }
};

// The largest change of any pixel between consecutive frames of the sweep in `frames` frames,
// each frame's photos blended over `window` frames each side (-1: preselection per frame, no
// PathPhotoSets).
double LargestFrameChange(const Renderer& renderer, int frames, int window) {
  const Sweep path;
  PathPhotoSets sets(renderer, path, frames, kWidth, kHeight, std::max(0, window));
  RenderResult previous, r;
  double largest = 0.0;
  for (int f = 0; f < frames; ++f) {
    const PathPose pose = path.Frame(f, frames);
    renderer.Render(FrameIntrinsics(pose, kWidth, kHeight), pose.cam_from_world, {}, &r,
                    window < 0 ? std::vector<float>{} : sets.Presence(f));
    if (f > 0) largest = std::max(largest, testing::LargestColourChange(r, previous, 3.5f, 1.5f));
    std::swap(previous, r);
  }
  return largest;
}

TEST(PathPhotoSets, PhotosFadeInAndOutInsteadOfPopping) {
  const CappedWall scene;
  const Renderer all = scene.wall.MakeRenderer(scene.Options(0));
  const Renderer capped = scene.wall.MakeRenderer(scene.Options(4));
  const double motion = LargestFrameChange(all, 97, -1);
  const double popping = LargestFrameChange(capped, 97, -1);
  const double coherent = LargestFrameChange(capped, 97, kDefaultPhotoSetWindow);
  std::printf("largest change between frames (97 frames): all photos %.4f; cap 4, per-frame sets %.4f, "
              "blended over %d frames each side %.4f\n", motion, popping, kDefaultPhotoSetWindow, coherent);
  // Measured: 0.0178 / 0.261 / see below. The per-frame cap pops (the test's subject): a photo
  // of the set leaves at once.
  EXPECT_GT(popping, 5.0 * motion);
  // Faded over 9 frames: a fraction of the pop per frame, plus the motion's own change.
  EXPECT_LT(coherent, 0.3 * popping) << "motion " << motion << ", popping " << popping;
}

TEST(PathPhotoSets, AFrameDependsOnlyOnItsIndexAndAgreeingSetsArePreselection) {
  const CappedWall scene;
  const Renderer renderer = scene.wall.MakeRenderer(scene.Options(4));
  const Sweep path;
  constexpr int kFrames = 33, kWindow = 3;
  PathPhotoSets sequential(renderer, path, kFrames, kWidth, kHeight, kWindow);
  int agreeing = 0, fading = 0;
  for (int f = 0; f < kFrames; ++f) {
    const PathPose pose = path.Frame(f, kFrames);
    const PinholeIntrinsics k = FrameIntrinsics(pose, kWidth, kHeight);
    const std::vector<float> presence = sequential.Presence(f);
    ASSERT_EQ(presence.size(), renderer.sources().size());
    // A fresh object (a shard or a resumed render starting here) gives the same photos.
    PathPhotoSets fresh(renderer, path, kFrames, kWidth, kHeight, kWindow);
    EXPECT_EQ(fresh.Presence(f), presence) << "frame " << f;
    // Only photos some frame of the window keeps, and in full those every one keeps.
    std::vector<float> ones(presence.size(), 0.0f);
    for (int32_t s : renderer.Preselect(k, pose.cam_from_world)) {
      EXPECT_GT(presence[s], 0.0f) << "frame " << f << ", its own photo " << s;
      ones[s] = 1.0f;
    }
    if (presence != ones) {
      ++fading;
      continue;
    }
    // Every frame of the window keeps the same photos: exactly the preselected frame.
    ++agreeing;
    RenderResult with, without;
    renderer.Render(k, pose.cam_from_world, {}, &with, presence);
    renderer.Render(k, pose.cam_from_world, {}, &without);
    EXPECT_EQ(with.color.data, without.color.data) << "frame " << f;
  }
  EXPECT_GT(agreeing, 0);
  EXPECT_GT(fading, 0);
  // Preselection that keeps every photo leaves nothing to blend.
  const Renderer all = scene.wall.MakeRenderer(scene.Options(0));
  EXPECT_TRUE(PathPhotoSets(all, path, kFrames, kWidth, kHeight, kWindow).Presence(5).empty());
}

}  // namespace
}  // namespace vdtm
