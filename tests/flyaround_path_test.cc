// The default fly-around path (`--path auto`) on captures that surround their subject and on
// captures of one side of it, synthetic and real: the frames stay where the photos see the scene.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "importers/project.h"
#include "path/auto_path.h"
#include "video/path_support.h"
#include "render_io/project_render.h"
#include "synth/synth.h"
#include "test_util.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 24;
constexpr int kWidth = 256, kHeight = 144;

// Of the proxy's pixels in the frame, those blended from photos (hole filling off).
double SeenFraction(const Renderer& renderer, const CameraPath& path, int frame) {
  const PathPose pose = path.Frame(frame, kFrames);
  const RenderResult r = renderer.Render(FrameIntrinsics(pose, kWidth, kHeight), pose.cam_from_world);
  size_t proxy = 0, seen = 0;
  for (PixelState s : r.state) {
    proxy += s != PixelState::kEmpty;
    seen += s == PixelState::kColoured;
  }
  return proxy == 0 ? 0.0 : static_cast<double>(seen) / proxy;
}

RenderOptions NoFill() {
  RenderOptions options;
  options.fill_holes = false;
  return options;
}

struct Capture {
  Project project;
  std::unique_ptr<Renderer> renderer;
};

Capture OpenCapture(const ProjectOptions& options) {
  Capture c{LoadProject(options), nullptr};
  c.renderer = std::make_unique<Renderer>(*c.project.mesh, NoFill());
  AddProjectSources(c.project, {}, c.renderer.get());
  return c;
}

fs::path SynthCapture(const test_util::TempDir& dir, double arc_deg) {
  SynthOptions options = testing::SmallCapture(12, 240, 180, 2);
  options.num_blue = 0;
  options.arc_deg = arc_deg;
  const fs::path out = dir.path() / ("arc" + std::to_string(static_cast<int>(arc_deg)));
  GenerateSyntheticCapture(options, out);
  return out;
}

TEST(AutoPath, PartialArcCaptureStaysWithThePhotos) {
  test_util::TempDir dir("auto_path_arc");
  ProjectOptions options;
  options.project_dir = SynthCapture(dir, 120.0);
  const Capture c = OpenCapture(options);
  const BoundingBox box = ComputeBoundingBox(*c.project.mesh);
  const AutoPath chosen = MakeAutoPath(c.project.model, box);
  EXPECT_FALSE(chosen.coverage.surrounds) << chosen.description;
  EXPECT_NEAR(chosen.coverage.span_deg, 120.0, 12.0) << chosen.description;
  ASSERT_NE(dynamic_cast<const ArcPath*>(chosen.path.get()), nullptr) << chosen.description;
  double worst = 1.0;
  for (int frame = 0; frame < kFrames; ++frame) {
    const double seen = SeenFraction(*c.renderer, *chosen.path, frame);
    worst = std::min(worst, seen);
    EXPECT_GE(seen, 0.9) << "frame " << frame;
  }
  std::printf("--arc 120, --path auto: worst frame %.1f%% of its proxy pixels seen by a photo\n", 100.0 * worst);
  std::vector<int> all(kFrames);
  for (int i = 0; i < kFrames; ++i) all[i] = i;
  const PathSupport auto_support =
      MeasurePathSupport(*c.renderer, c.project.model, *chosen.path, kFrames, all, kWidth, kHeight);
  EXPECT_TRUE(auto_support.unsupported.empty()) << FrameRanges(auto_support.unsupported);
  // The full circle goes behind the building, where no photo looks: the check names those frames.
  const auto orbit = MakeOrbitPath(c.project.model, box);
  const PathSupport orbit_support =
      MeasurePathSupport(*c.renderer, c.project.model, *orbit, kFrames, all, kWidth, kHeight);
  std::printf("--arc 120, --path orbit: frames %s leave the photos' support\n",
              FrameRanges(orbit_support.unsupported).c_str());
  EXPECT_GE(orbit_support.unsupported.size(), static_cast<size_t>(kFrames / 3));
  EXPECT_LT(orbit_support.unsupported.size(), static_cast<size_t>(kFrames));
}

TEST(AutoPath, SurroundingCaptureOrbits) {
  test_util::TempDir dir("auto_path_ring");
  ProjectOptions options;
  options.project_dir = SynthCapture(dir, 360.0);
  const Project project = LoadProject(options);
  const AutoPath chosen = MakeAutoPath(project.model, ComputeBoundingBox(*project.mesh));
  EXPECT_TRUE(chosen.coverage.surrounds) << chosen.description;
  EXPECT_LE(chosen.coverage.largest_gap_deg, kMaxOrbitGapDeg);
  EXPECT_NE(dynamic_cast<const OrbitPath*>(chosen.path.get()), nullptr) << chosen.description;
}

// A real façade: the default path's worst frame is covered at least 80 % as well as the photos
// path's median frame (hole filling off).
TEST(AutoPath, LundDoorDefaultPathIsCoveredLikeThePhotosPath) {
  const fs::path dataset = test_util::SharedDataset("lund_door");
  if (!fs::exists(dataset)) GTEST_SKIP() << "dataset missing";
  test_util::TempDir dir("auto_path_lund");
  const fs::path proxy = dir.path() / "proxy.ply";
  const auto fit = test_util::RunCommand(test_util::Vdtm() + " proxy " + test_util::Quote(dataset) +
                                         " -o " + test_util::Quote(proxy));
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  ProjectOptions options;
  options.project_dir = dataset;
  options.mesh_path = proxy;
  const Capture c = OpenCapture(options);
  const AutoPath chosen = MakeAutoPath(c.project.model, ComputeBoundingBox(*c.project.mesh));
  EXPECT_FALSE(chosen.coverage.surrounds) << chosen.description;
  const auto photos = MakePhotosPath(c.project.model);
  std::vector<double> auto_seen, photos_seen;
  for (int frame = 0; frame < kFrames; ++frame) {
    auto_seen.push_back(SeenFraction(*c.renderer, *chosen.path, frame));
    photos_seen.push_back(SeenFraction(*c.renderer, *photos, frame));
  }
  std::sort(photos_seen.begin(), photos_seen.end());
  const double worst_auto = *std::min_element(auto_seen.begin(), auto_seen.end());
  const double median_photos = photos_seen[photos_seen.size() / 2];
  std::printf("lund_door: --path auto worst frame %.1f%% seen, --path photos median %.1f%%\n",
              100.0 * worst_auto, 100.0 * median_photos);
  EXPECT_GE(worst_auto, 0.8 * median_photos);
}

}  // namespace
}  // namespace vdtm
