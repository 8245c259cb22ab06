// `vdtm refine` keeps the proxy's frame (issue 18): sample_project's 24 poses perturbed by 0.5 deg
// and 1 % of the scene size (this file's own seed), refined, and compared with the exact poses
// in the frame the user renders in (the proxy's: no alignment) as well as after the best
// similarity; also with 10 % of the observations made outliers, and with a 2 % focal error
// under --free auto. The sparse points stay exact, so they hold the true frame: a refinement
// whose datum comes from the points lands on it, one whose datum comes from the noisy cameras
// is off by their mean error (0.2-0.7 deg before this issue).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "core/statistics.h"
#include "importers/colmap/colmap_io.h"
#include "refine/similarity.h"
#include "synth/scene.h"
#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;
using test_util::TempDir;
using test_util::Vdtm;

constexpr uint64_t kSeed = 18;

const fs::path& SampleProject() {
  static const fs::path path = fs::path(VDTM_SOURCE_DIR) / "sample_project";
  return path;
}

double SceneSize() {
  static const double size = BuildSynthScene().size;  // the building's diagonal, 18.6 m
  return size;
}

struct Perturbation {
  double outlier_fraction = 0.0;  // of the observations, moved to a uniform random pixel
  double focal_error = 0.0;       // relative
};

// Every pose turned by N(0, 0.5 deg) about a random axis and its centre moved by N(0, 1 % of
// the scene size) per axis; points exact.
Reconstruction Perturbed(const Reconstruction& truth, const Perturbation& p) {
  Reconstruction model = truth;
  std::mt19937_64 rng(kSeed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (Image& image : model.images) {
    const glm::dvec3 axis = glm::normalize(glm::dvec3(normal(rng), normal(rng), normal(rng)));
    const glm::dquat turn = glm::angleAxis(0.5 * M_PI / 180.0 * normal(rng), axis);
    const glm::dvec3 center =
        image.CenterInWorld() + 0.01 * SceneSize() * glm::dvec3(normal(rng), normal(rng), normal(rng));
    image.cam_from_world.rotation = glm::normalize(turn * image.cam_from_world.rotation);
    image.cam_from_world.translation = -(image.cam_from_world.rotation * center);
    const Camera& camera = model.CameraOf(image);
    for (Point2D& observation : image.points2D) {
      if (observation.point3D_id == kInvalidPoint3DId || !(unit(rng) < p.outlier_fraction)) continue;
      observation.xy = {camera.width * unit(rng), camera.height * unit(rng)};
    }
  }
  for (Camera& camera : model.cameras) {
    for (int i : GetCameraModel(camera.model).focal_idxs) {
      camera.params[static_cast<size_t>(i)] *= 1.0 + p.focal_error;
    }
  }
  model.RebuildIndex();
  return model;
}

// sample_project with `model` as its sparse/0.
void WriteProject(const Reconstruction& model, const fs::path& project) {
  fs::create_directories(project);
  for (const char* part : {"images", "masks"}) {
    fs::copy(SampleProject() / part, project / part, fs::copy_options::recursive);
  }
  fs::copy_file(SampleProject() / "proxy.ply", project / "proxy.ply");
  WriteReconstruction(model, project / "sparse" / "0", ColmapFormat::kText);
}

struct Outcome {
  PoseComparison before, aligned, as_given;
  nlohmann::json report;
  double reprojection_median = 0.0;  // of the written points in the written cameras, inliers
};

Outcome RefineCopy(const Perturbation& perturbation, const std::string& flags, const char* tag) {
  const TempDir dir(std::string("refine_frame_") + tag);
  const Reconstruction truth = ReadReconstruction(SampleProject() / "sparse" / "0");
  const Reconstruction noisy = Perturbed(truth, perturbation);
  WriteProject(noisy, dir.path() / "project");
  const fs::path out = dir.path() / "refined";
  const fs::path json = dir.path() / "report.json";
  const auto result = RunCommand(Vdtm() + " refine " + Quote(dir.path() / "project") + " -o " +
                                 Quote(out) + " --json " + Quote(json) + " -q " + flags);
  EXPECT_EQ(result.exit_code, 0) << result.err;
  Outcome outcome;
  const Reconstruction refined = ReadReconstruction(out);
  outcome.before = ComparePoses(noisy, truth, PoseFrame::kAsGiven);
  outcome.aligned = ComparePoses(refined, truth);
  outcome.as_given = ComparePoses(refined, truth, PoseFrame::kAsGiven);
  std::ifstream in(json);
  outcome.report = nlohmann::json::parse(in);
  // The written points against the written cameras, over the observations left exact.
  std::vector<double> errors;
  for (size_t i = 0; i < refined.images.size(); ++i) {
    const Image& image = refined.images[i];
    for (size_t k = 0; k < image.points2D.size(); ++k) {
      const Point2D& observation = image.points2D[k];
      if (observation.point3D_id == kInvalidPoint3DId ||
          observation.xy != truth.images[i].points2D[k].xy) {
        continue;
      }
      const Point3D* point = refined.FindPoint3D(observation.point3D_id);
      const auto xy = refined.CameraOf(image).ImageFromCam(image.cam_from_world * point->xyz);
      if (xy) errors.push_back(glm::length(*xy - observation.xy));
    }
  }
  outcome.reprojection_median = Median(errors);
  const double size = SceneSize();
  std::printf("%s: median rotation error %.4f deg -> %.5f deg in the proxy's frame (%.5f aligned); "
              "centre %.4f %% -> %.5f %% of the scene (%.5f %% aligned); points moved median "
              "%.3g %%, datum on %d points; written points reproject within %.3g px (median); "
              "kept %s\n",
              tag, outcome.before.median_rotation_deg, outcome.as_given.median_rotation_deg,
              outcome.aligned.median_rotation_deg, 100.0 * outcome.before.median_center_error / size,
              100.0 * outcome.as_given.median_center_error / size,
              100.0 * outcome.aligned.median_center_error / size,
              100.0 * outcome.report.value("/points_moved/median"_json_pointer, 0.0) / size,
              outcome.report.value("datum_points", 0), outcome.reprojection_median,
              outcome.report.value("freedom", std::string()).c_str());
  return outcome;
}

// The refinement before issue 18 (datum from the input camera centres) on the same draws, after
// alignment: median rotation error in degrees and centre error in % of the scene.
struct AlignedFigures {
  double rotation_deg;
  double center_percent;
};
constexpr AlignedFigures kBeforePoses{0.00107, 0.00115};
constexpr AlignedFigures kBeforeOutliers{0.00112, 0.00215};
constexpr AlignedFigures kBeforeFocal{0.00236, 0.00729};
// How far those figures sit from the objective's optimum. The last photometric solve stops at
// its iteration cap (15), and where it stops depends on where it started: run to convergence
// (tolerances x 1e-3, 110-153 iterations), the poses draw ends at 0.0012 deg / 0.0025 % with
// either datum, while capped it ends at 0.00107 / 0.00115 % from the old datum's start (the rig
// 0.25 deg off the proxy) and at 0.00109 / 0.0025 % from the new one's.
constexpr AlignedFigures kConvergenceSpread{0.0002, 0.0015};

// The tolerances: in the proxy's frame 0.05 deg and 0.05 % of the scene (median); after
// alignment no worse than the refinement before the issue, within the convergence spread; the
// noise itself at least ten times the frame tolerance.
void ExpectInTheProxysFrame(const Outcome& o, const AlignedFigures& before) {
  const double size = SceneSize();
  ASSERT_EQ(o.as_given.matched, 24u);
  EXPECT_GT(o.before.median_rotation_deg, 0.2);
  EXPECT_GT(o.before.median_center_error, 0.005 * size);
  EXPECT_LE(o.as_given.median_rotation_deg, 0.05);
  EXPECT_LE(o.as_given.median_center_error, 0.0005 * size);
  EXPECT_LE(o.aligned.median_rotation_deg, before.rotation_deg + kConvergenceSpread.rotation_deg);
  EXPECT_LE(100.0 * o.aligned.median_center_error / size,
            before.center_percent + kConvergenceSpread.center_percent);
  // Points: the datum used them, they barely moved, and they agree with the written cameras.
  EXPECT_GT(o.report.value("datum_points", 0), 1000);
  EXPECT_LT(o.report.value("/points_moved/median"_json_pointer, 1.0), 0.0005 * size);
  EXPECT_LT(o.reprojection_median, 0.05);
}

TEST(RefineFrame, PosesReturnToTheProxysFrame) {
  ExpectInTheProxysFrame(RefineCopy({}, "", "poses"), kBeforePoses);
}

TEST(RefineFrame, TenPercentOutlierObservations) {
  ExpectInTheProxysFrame(RefineCopy({0.1, 0.0}, "", "outliers"), kBeforeOutliers);
}

TEST(RefineFrame, TwoPercentFocalErrorUnderFreeAuto) {
  const Outcome o = RefineCopy({0.0, 0.02}, "--free auto", "focal");
  EXPECT_EQ(o.report["freedom"], "poses+focal");
  ExpectInTheProxysFrame(o, kBeforeFocal);
}

}  // namespace
}  // namespace vdtm
