// pipelines/photos_to_flyaround.sh end to end: photographs alone in, a video out. Runs the real
// COLMAP (CPU), `vdtm proxy`, `vdtm relief` and `vdtm flyaround`; slow (minutes), so labelled `slow`.
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "importers/image_io.h"
#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;
using test_util::Vdtm;

// COLMAP end to end takes minutes on two cores (the README's pipeline table has the figures), so
// these are `slow` (Release run only). VDTM_SKIP_PIPELINE_TESTS=1 skips them for a quick local
// loop.
bool PipelineTestsWanted() {
  const char* skip = std::getenv("VDTM_SKIP_PIPELINE_TESTS");
  return skip == nullptr || std::string(skip) != "1";
}

#define SKIP_UNLESS_WANTED()                                                                  \
  if (!PipelineTestsWanted()) GTEST_SKIP() << "VDTM_SKIP_PIPELINE_TESTS=1: COLMAP end to end skipped"

std::string Pipeline() {
  return "VDTM=" + Vdtm() + " bash " +
         Quote(fs::path(VDTM_SOURCE_DIR) / "pipelines" / "photos_to_flyaround.sh");
}

// Fraction of a frame's pixels that are not the black background.
double Coverage(const fs::path& frame) {
  const FloatImage image = ReadImageLinear(frame);
  size_t covered = 0;
  for (size_t i = 0; i < static_cast<size_t>(image.width) * image.height; ++i) {
    const float* p = &image.data[i * 3];
    covered += (p[0] + p[1] + p[2]) > 0.0f;
  }
  return static_cast<double>(covered) / (static_cast<double>(image.width) * image.height);
}

TEST(PhotosToFlyaround, RealCaptureLundDoor) {
  SKIP_UNLESS_WANTED();
  const fs::path images = test_util::SharedDataset("lund_door") / "images";
  if (!fs::exists(images)) GTEST_SKIP() << "dataset missing: " << images;
  if (!test_util::HaveColmap()) GTEST_SKIP() << "colmap is not installed (cmake/setup.sh installs it)";
  test_util::TempDir dir("pipeline_lund");
  const fs::path out = dir.path() / "work";
  const std::string command = Pipeline() + " " + Quote(images) + " " + Quote(out) +
                              " --matcher sequential --plain-sift -- --path photos --frames 12 --size 240x360 -q";
  const auto run = RunCommand(command);
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  // The forced matcher and SIFT, and COLMAP's medium-quality caps (the photos are 1296x1936).
  EXPECT_NE(run.out.find("plan: matcher sequential (--matcher sequential"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("plan: plain SIFT; at most 4096 features per photo of at most 1600 px"),
            std::string::npos) << run.out;
  EXPECT_NE(run.out.find("registers 12 of 12 photos"), std::string::npos) << run.out;
  EXPECT_EQ(test_util::VideoFrameCount(out / "flyaround.mp4"), 12);
  // The fitted proxy refined by model-based stereo is what was rendered (on by default).
  EXPECT_TRUE(fs::exists(out / "relief.ply"));
  EXPECT_NE(run.out.find("moved "), std::string::npos) << run.out;
  // Along the photos' own path the proxy fills most of every frame.
  for (int i = 0; i < 12; i += 5) {
    const std::string name = test_util::FrameName(i);
    EXPECT_GT(Coverage(out / "flyaround_frames" / name), 0.5) << name;
  }
  // Idempotent: a second run reuses every finished step.
  const auto again = RunCommand(command);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("features: done earlier, skipped"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("mapper: done earlier, skipped"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("relief: done earlier, skipped"), std::string::npos) << again.out;
}

TEST(PhotosToFlyaround, SyntheticCaptureImagesAlone) {
  SKIP_UNLESS_WANTED();
  if (!test_util::HaveColmap()) GTEST_SKIP() << "colmap is not installed (cmake/setup.sh installs it)";
  const fs::path images = fs::path(VDTM_SOURCE_DIR) / "sample_project" / "images";
  test_util::TempDir dir("pipeline_synth");
  const fs::path out = dir.path() / "work";
  // 24 photos 26-36 degrees apart: every pair, with the wide-baseline SIFT. By default it comes
  // after plain SIFT, which finds no initial pair on these (README); forced here to spare CI the
  // plain pass (PipelinePlan.PhotosLeftOutByPlainSiftGetTheWideBaselineSettings shows the two).
  const auto run = RunCommand(Pipeline() + " " + Quote(images) + " " + Quote(out) +
                              " --robust-sift -- --frames 8 --size 160x120 -q");
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("plan: matcher exhaustive (24 photos, at most 40: every pair (276 pairs))"),
            std::string::npos) << run.out;
  EXPECT_NE(run.out.find("plan: SIFT with affine shape, domain-size pooling and guided matching"),
            std::string::npos) << run.out;
  EXPECT_NE(run.out.find("registers 24 of 24 photos"), std::string::npos) << run.out;
  EXPECT_EQ(test_util::VideoFrameCount(out / "flyaround.mp4"), 8);
}

TEST(PhotosToFlyaround, FailureNamesTheStep) {
  test_util::TempDir dir("pipeline_fail");
  fs::create_directories(dir.path() / "images");
  std::ofstream(dir.path() / "images" / "not_a_photo.jpg") << "garbage";
  const auto run = RunCommand(Pipeline() + " " + Quote(dir.path() / "images") + " " +
                              Quote(dir.path() / "work"));
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.err.find("photos_to_flyaround: "), std::string::npos) << run.err;
  EXPECT_TRUE(fs::exists(dir.path() / "work" / "logs"));  // left for inspection
}

}  // namespace
}  // namespace vdtm
