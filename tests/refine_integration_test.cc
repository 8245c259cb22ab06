// `vdtm refine` on small synthetic captures (`vdtm synth` with pose noise 0.5 deg / 1 % of the
// scene size): errors against the truth after a similarity alignment, a noise-free capture
// staying put, the report, and the refusal to write over the input.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "importers/colmap/colmap_io.h"
#include "refine/similarity.h"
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

SynthOptions SmallCapture(double noise_deg, double noise_frac) {
  SynthOptions options = testing::SmallCapture(12, 320, 240, 2);
  options.seed = 3;
  options.pose_noise_deg = noise_deg;
  options.pose_noise_frac = noise_frac;
  return options;
}

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(RefineIntegration, NoisyPosesErrorsDropTenfold) {
  const TempDir dir("refine_noisy");
  const fs::path project = dir.path() / "capture";
  GenerateSyntheticCapture(SmallCapture(0.5, 0.01), project);
  const fs::path out = dir.path() / "refined";
  const fs::path json = dir.path() / "report.json";
  const auto result = RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(out) +
                                 " --json " + Quote(json));
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("reprojection RMS"), std::string::npos) << result.out;

  const Reconstruction truth = ReadReconstruction(project / "truth" / "sparse" / "0");
  const Reconstruction noisy = ReadReconstruction(project / "sparse" / "0");
  const Reconstruction refined = ReadReconstruction(out);
  EXPECT_EQ(DetectColmapFormat(out), ColmapFormat::kText);  // the input's format
  const PoseComparison before = ComparePoses(noisy, truth);
  const PoseComparison after = ComparePoses(refined, truth);
  ASSERT_EQ(after.matched, 12u);
  std::printf("median rotation error %.4f -> %.5f deg, centre error %.4g -> %.4g\n",
              before.median_rotation_deg, after.median_rotation_deg, before.median_center_error,
              after.median_center_error);
  EXPECT_GT(before.median_rotation_deg, 0.2);
  EXPECT_LE(after.median_rotation_deg * 10.0, before.median_rotation_deg);
  EXPECT_LE(after.median_center_error * 10.0, before.median_center_error);

  const nlohmann::json report = ReadJson(json);
  EXPECT_EQ(report["freedom"], "poses");
  EXPECT_EQ(report["cameras"].size(), 12u);
  EXPECT_LT(report["after"]["reprojection_rms_px"].get<double>(),
            0.1 * report["before"]["reprojection_rms_px"].get<double>());
  EXPECT_LT(report["after"]["heldout_rms"].get<double>(),
            report["before"]["heldout_rms"].get<double>());
  EXPECT_GT(report["samples"].get<int>(), 1000);
  EXPECT_FALSE(report["stages"].empty());
}

TEST(RefineIntegration, NoiseFreeInputStaysPut) {
  const TempDir dir("refine_clean");
  const fs::path project = dir.path() / "capture";
  GenerateSyntheticCapture(SmallCapture(0.0, 0.0), project);
  const fs::path out = dir.path() / "refined";
  const fs::path json = dir.path() / "report.json";
  const auto result = RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(out) +
                                 " --json " + Quote(json) + " -q");
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const Reconstruction input = ReadReconstruction(project / "sparse" / "0");
  const Reconstruction refined = ReadReconstruction(out);
  const double scene_size = ReadJson(json)["scene_size"].get<double>();
  // Without alignment: the datum itself must not drift either. Stated tolerance: 0.03 degrees
  // and 1e-4 of the scene size (the photometric term on a proxy without the scene's relief
  // pulls a little).
  double worst_rotation = 0.0, worst_shift = 0.0;
  for (size_t i = 0; i < input.images.size(); ++i) {
    worst_rotation =
        std::max(worst_rotation, RotationAngleDegrees(input.images[i].cam_from_world.rotation,
                                                      refined.images[i].cam_from_world.rotation));
    worst_shift = std::max(worst_shift, glm::length(input.images[i].CenterInWorld() -
                                                    refined.images[i].CenterInWorld()));
  }
  std::printf("noise-free: largest rotation change %.5f deg, centre change %.3g of the scene\n",
              worst_rotation, worst_shift / scene_size);
  EXPECT_LT(worst_rotation, 0.03);
  EXPECT_LT(worst_shift, 1e-4 * scene_size);
}

TEST(RefineIntegration, SparsePointsOnlyRecoverExactPoses) {
  // Exact observations: reprojection alone recovers the truth up to a similarity, with the
  // points free (gauge: a camera and a distance) and with the points fixed (they are the truth).
  const TempDir dir("refine_sparse");
  const fs::path project = dir.path() / "capture";
  GenerateSyntheticCapture(SmallCapture(0.5, 0.01), project);
  const Reconstruction truth = ReadReconstruction(project / "truth" / "sparse" / "0");
  for (const std::string flags :
       {"--photometric-weight 0", "--photometric-weight 0 --fix-points"}) {
    const fs::path out = dir.path() / ("refined" + std::to_string(flags.size()));
    const auto result =
        RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(out) + " -q " + flags);
    ASSERT_EQ(result.exit_code, 0) << result.err;
    const PoseComparison after = ComparePoses(ReadReconstruction(out), truth);
    EXPECT_LT(after.median_rotation_deg, 1e-5) << flags;
  }
}

TEST(RefineIntegration, UnderconstrainedPhotosStayFixedWithAWarning) {
  // Demanding 300 sparse observations per photo (and an impossible photometric count) fixes the
  // photos with fewer, by name; the others still move.
  const TempDir dir("refine_fixed");
  const fs::path project = dir.path() / "capture";
  GenerateSyntheticCapture(SmallCapture(0.5, 0.01), project);
  const fs::path out = dir.path() / "refined";
  const fs::path json = dir.path() / "report.json";
  const auto result =
      RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(out) +
                 " --min-points 300 --min-photometric 100000000 --json " + Quote(json));
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const nlohmann::json report = ReadJson(json);
  int fixed = 0, moved = 0;
  for (const auto& camera : report["cameras"]) {
    const std::string name = camera["name"];
    if (camera["point_observations"].get<int>() < 300) {
      EXPECT_TRUE(camera["fixed"].get<bool>()) << name;
      EXPECT_LT(camera["rotation_change_deg"].get<double>(), 1e-6) << name;
      EXPECT_NE(result.out.find("warning   " + name), std::string::npos) << result.out;
      ++fixed;
    } else {
      EXPECT_GT(camera["rotation_change_deg"].get<double>(), 0.0) << name;
      ++moved;
    }
  }
  EXPECT_GT(fixed, 0);
  EXPECT_GT(moved, 1);
}

TEST(RefineIntegration, RefusesToWriteOverItsInput) {
  const TempDir dir("refine_refuse");
  const fs::path project = dir.path() / "capture";
  GenerateSyntheticCapture(SmallCapture(0.0, 0.0), project);
  const auto result =
      RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(project / "sparse" / "0"));
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_EQ(result.err, "vdtm: error: " + (project / "sparse" / "0").string() +
                            ": -o is the model folder " + (project / "sparse" / "0").string() +
                            "; vdtm never writes into its inputs\n");
  // Another input folder is refused too, and a non-empty folder that is no input.
  const auto again =
      RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(project / "images"));
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_EQ(again.err, "vdtm: error: " + (project / "images").string() + ": -o is the photos folder " +
                           (project / "images").string() + "; vdtm never writes into its inputs\n");
  const auto full = RunCommand(Vdtm() + " refine " + Quote(project) + " -o " + Quote(project / "truth"));
  EXPECT_EQ(full.exit_code, 1);
  EXPECT_NE(full.err.find("not an empty folder"), std::string::npos) << full.err;
}

}  // namespace
}  // namespace vdtm
