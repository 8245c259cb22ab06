// `vdtm refine --free auto` (model selection by held-out photometric error) and the held-out-view
// PSNR of `vdtm render` before and after refinement, on synthetic captures. Each refinement of
// three levels takes some 20 s, hence the slow label.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "eval/metrics.h"
#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "synth/synth.h"
#include "test_util.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;
using test_util::TempDir;
using test_util::Vdtm;

SynthOptions NoisyCapture(double focal_error) {
  SynthOptions options = testing::SmallCapture(12, 320, 240, 3);
  options.seed = 3;
  options.pose_noise_deg = 0.5;
  options.pose_noise_frac = 0.01;
  options.focal_error = focal_error;
  return options;
}

nlohmann::json RefineAuto(const fs::path& project, const fs::path& out) {
  const fs::path json = out.string() + ".json";
  const auto result = RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(out) +
                                 " --free auto --json " + Quote(json));
  EXPECT_EQ(result.exit_code, 0) << result.err;
  std::printf("%s", result.out.c_str());
  std::ifstream in(json);
  return nlohmann::json::parse(in);
}

TEST(RefineAuto, KeepsPosesOnlyWhenTheIntrinsicsAreExact) {
  const TempDir dir("refine_auto_exact");
  GenerateSyntheticCapture(NoisyCapture(0.0), dir.path() / "capture");
  const nlohmann::json report = RefineAuto(dir.path() / "capture", dir.path() / "refined");
  EXPECT_EQ(report["freedom"], "poses");
  EXPECT_EQ(report["trials"].size(), 3u);
}

TEST(RefineAuto, FreesTheFocalLengthWhenItIsTwoPercentOff) {
  const TempDir dir("refine_auto_focal");
  GenerateSyntheticCapture(NoisyCapture(0.02), dir.path() / "capture");
  const nlohmann::json report = RefineAuto(dir.path() / "capture", dir.path() / "refined");
  EXPECT_NE(report["freedom"], "poses");
  // The focal length comes back to the truth's.
  const Reconstruction truth =
      ReadReconstruction(dir.path() / "capture" / "truth" / "sparse" / "0");
  const Reconstruction refined = ReadReconstruction(dir.path() / "refined");
  const double f_true = truth.cameras[0].params[0], f_refined = refined.cameras[0].params[0];
  std::printf("focal %.3f (truth %.3f, input %.3f)\n", f_refined, f_true, f_true * 1.02);
  EXPECT_NEAR(f_refined / f_true, 1.0, 0.002);
}

TEST(RefineRender, HeldOutPsnrRises) {
  const TempDir dir("refine_psnr");
  const fs::path project = dir.path() / "capture";
  GenerateSyntheticCapture(NoisyCapture(0.0), project);
  const fs::path out = dir.path() / "refined";
  ASSERT_EQ(
      RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(out) + " -q").exit_code, 0);
  const fs::path views = project / "truth" / "heldout" / "sparse" / "0";
  const Reconstruction heldout = ReadReconstruction(views);
  double sum_before = 0.0, sum_after = 0.0;
  for (const Image& view : heldout.images) {
    const FloatImage truth = ReadImageLinear(project / "truth" / "heldout" / "images" / view.name);
    // Scored where both renders have colour (the proxy's coverage; the background is empty).
    FloatImage renders[2];
    for (int k = 0; k < 2; ++k) {
      const fs::path image = dir.path() / (std::to_string(k) + "_" + view.name);
      std::string command = Vdtm() + " render " + Quote(project) + " --view " + view.name +
                            " --views " + Quote(views) + " -o " + Quote(image);
      if (k == 1) command += " --sparse " + Quote(out);
      const auto result = RunCommand(command);
      ASSERT_EQ(result.exit_code, 0) << result.err;
      renders[k] = ReadImageLinear(image);
    }
    FloatImage use(truth.width, truth.height, 1, 0.0f);
    for (int y = 0; y < truth.height; ++y) {
      for (int x = 0; x < truth.width; ++x) {
        bool both = true;
        for (const FloatImage& r : renders) {
          const float* p = r.pixel(x, y);
          both = both && (p[0] > 0.0f || p[1] > 0.0f || p[2] > 0.0f);
        }
        use.at(x, y) = both ? 1.0f : 0.0f;
      }
    }
    const double psnr[2] = {CompareImages(renders[0], truth, &use).psnr,
                            CompareImages(renders[1], truth, &use).psnr};
    std::printf("%s: PSNR %.2f dB -> %.2f dB\n", view.name.c_str(), psnr[0], psnr[1]);
    sum_before += psnr[0];
    sum_after += psnr[1];
  }
  const double n = static_cast<double>(heldout.images.size());
  std::printf("mean held-out PSNR %.2f dB -> %.2f dB (%+.2f dB)\n", sum_before / n, sum_after / n,
              (sum_after - sum_before) / n);
  EXPECT_GT(sum_after / n, sum_before / n);
}

}  // namespace
}  // namespace vdtm
