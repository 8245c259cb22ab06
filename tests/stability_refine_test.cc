// Numerical stability of the pose refinement at the extremes (issue 7), in process on small
// sparse reconstructions built in memory (exact observations; the photometric term off): a
// camera with one observation, points at infinity-like depth, a noise-free problem that must not
// move, and a scene 1e6 away from the origin, which must converge like the same scene at the
// origin.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "refine/refine.h"
#include "refine/similarity.h"
#include "geometry/pinhole.h"

namespace vdtm {
namespace {

// Cameras on an arc around a cloud of points, every point observed exactly where it projects;
// optionally `far_points` points at `far_distance` ahead of the arc.
Reconstruction MakeScene(int num_images, int num_points, int far_points, double far_distance,
                         uint64_t seed = 7) {
  Reconstruction model;
  Camera camera;
  camera.camera_id = 1;
  camera.model = CameraModelId::kPinhole;
  camera.width = 320;
  camera.height = 240;
  camera.params = {300.0, 300.0, 160.0, 120.0};
  model.cameras.push_back(camera);
  for (int i = 0; i < num_images; ++i) {
    // An arc of 120 degrees, so that distant points ahead are seen by every camera.
    const double a = -M_PI / 3 + 2.0 * M_PI / 3 * i / std::max(1, num_images - 1);
    Image image;
    image.image_id = static_cast<uint32_t>(i + 1);
    image.camera_id = 1;
    image.name = "image" + std::to_string(i) + ".png";
    const glm::dvec3 center(6.0 * std::sin(a), -1.0 - 0.3 * (i % 3), -6.0 * std::cos(a));
    image.cam_from_world = LookAt(center, {0, 0, 0}, {0, -1, 0});
    model.images.push_back(image);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<glm::dvec3> points;
  for (int p = 0; p < num_points; ++p) points.push_back(1.5 * glm::dvec3(unit(rng), unit(rng), unit(rng)));
  for (int p = 0; p < far_points; ++p) {
    // Ahead of the arc (+z), within +-15 degrees.
    const glm::dvec3 dir = glm::normalize(glm::dvec3(0.25 * unit(rng), 0.2 * unit(rng), 1.0));
    points.push_back(far_distance * dir);
  }
  for (size_t p = 0; p < points.size(); ++p) {
    Point3D point;
    point.point3D_id = p + 1;
    point.xyz = points[p];
    for (Image& image : model.images) {
      const std::optional<glm::dvec2> xy = camera.ImageFromCam(image.cam_from_world * points[p]);
      if (!xy || xy->x < 0 || xy->y < 0 || xy->x > 320 || xy->y > 240) continue;
      point.track.push_back({image.image_id, static_cast<uint32_t>(image.points2D.size())});
      image.points2D.push_back({*xy, point.point3D_id});
    }
    if (point.track.size() >= 2) model.points3D.push_back(point);
  }
  // Drop observations of points that were not kept.
  model.RebuildIndex();
  for (Image& image : model.images) {
    for (Point2D& obs : image.points2D) {
      if (model.FindPoint3D(obs.point3D_id) == nullptr) obs.point3D_id = kInvalidPoint3DId;
    }
  }
  model.RebuildIndex();
  return model;
}

// Rotation (deg) and centre (fraction of `size`) noise on every pose; the first stays exact.
Reconstruction WithPoseNoise(const Reconstruction& truth, double degrees, double fraction,
                             double size, uint64_t seed = 11) {
  Reconstruction noisy = truth;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (size_t i = 1; i < noisy.images.size(); ++i) {
    Image& image = noisy.images[i];
    const glm::dvec3 axis = glm::normalize(glm::dvec3(normal(rng), normal(rng), normal(rng)));
    const glm::dquat turn = glm::angleAxis(degrees * M_PI / 180.0 * normal(rng), axis);
    const glm::dvec3 center = image.CenterInWorld() +
                              fraction * size * glm::dvec3(normal(rng), normal(rng), normal(rng));
    image.cam_from_world.rotation = glm::normalize(turn * image.cam_from_world.rotation);
    image.cam_from_world.translation = -(image.cam_from_world.rotation * center);
  }
  noisy.RebuildIndex();
  return noisy;
}

Reconstruction Translated(const Reconstruction& model, const glm::dvec3& offset) {
  Reconstruction out = model;
  for (Image& image : out.images) {
    image.cam_from_world.translation -= image.cam_from_world.rotation * offset;
  }
  for (Point3D& p : out.points3D) p.xyz += offset;
  out.RebuildIndex();
  return out;
}

RefineOptions SparseOnly() {
  RefineOptions options;
  options.photometric_weight = 0.0;
  options.num_threads = 1;
  return options;
}

RefineReport Refine(const Reconstruction& input, Reconstruction* output,
                    const RefineOptions& options = SparseOnly()) {
  return RefineReconstruction(input, nullptr, {}, options, output, nullptr);
}

struct Change {
  double rotation_deg = 0.0, center = 0.0;
};
Change LargestChange(const Reconstruction& a, const Reconstruction& b) {
  Change worst;
  for (size_t i = 0; i < a.images.size(); ++i) {
    worst.rotation_deg = std::max(worst.rotation_deg, RotationAngleDegrees(a.images[i].cam_from_world.rotation,
                                                                           b.images[i].cam_from_world.rotation));
    worst.center = std::max(worst.center,
                            glm::length(a.images[i].CenterInWorld() - b.images[i].CenterInWorld()));
  }
  return worst;
}

bool AllFinite(const Reconstruction& model) {
  for (const Image& image : model.images) {
    const Rigid3d& t = image.cam_from_world;
    for (double v : {t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z, t.translation.x,
                     t.translation.y, t.translation.z}) {
      if (!std::isfinite(v)) return false;
    }
  }
  for (const Point3D& p : model.points3D) {
    if (!std::isfinite(p.xyz.x) || !std::isfinite(p.xyz.y) || !std::isfinite(p.xyz.z)) return false;
  }
  return true;
}

TEST(StabilityRefine, NoiseFreeProblemDoesNotMove) {
  const Reconstruction truth = MakeScene(8, 150, 0, 0.0);
  Reconstruction refined;
  const RefineReport report = Refine(truth, &refined);
  const Change change = LargestChange(truth, refined);
  std::printf("noise-free: largest rotation change %.3g deg, centre change %.3g of the scene; "
              "reprojection RMS %.3g -> %.3g px\n",
              change.rotation_deg, change.center / report.scene_size,
              report.before.reprojection_rms_pixels, report.after.reprojection_rms_pixels);
  EXPECT_LT(change.rotation_deg, 1e-6);
  EXPECT_LT(change.center, 1e-8 * report.scene_size);
  EXPECT_LT(report.after.reprojection_rms_pixels, 1e-6);
}

TEST(StabilityRefine, CameraWithOneObservationIsLeftFixedWithAWarning) {
  Reconstruction truth = MakeScene(8, 150, 0, 0.0);
  // The last image keeps a single observation.
  Image& lonely = truth.images.back();
  int kept = 0;
  for (Point2D& obs : lonely.points2D) {
    if (obs.point3D_id == kInvalidPoint3DId) continue;
    if (kept++ > 0) obs.point3D_id = kInvalidPoint3DId;
  }
  // Tracks must agree with the observations.
  for (Point3D& p : truth.points3D) {
    std::vector<TrackElement> track;
    for (const TrackElement& t : p.track) {
      const Image* image = nullptr;
      for (const Image& candidate : truth.images) {
        if (candidate.image_id == t.image_id) image = &candidate;
      }
      if (image->points2D[t.point2D_idx].point3D_id == p.point3D_id) track.push_back(t);
    }
    p.track = track;
  }
  truth.RebuildIndex();
  const Reconstruction noisy = WithPoseNoise(truth, 0.5, 0.01, 3.0);
  Reconstruction refined;
  const RefineReport report = Refine(noisy, &refined);
  ASSERT_TRUE(AllFinite(refined));
  const RefineCameraChange& change = report.cameras.back();
  std::string warnings;
  for (const std::string& w : report.warnings) warnings += w + "\n";
  // The others, compared without the lonely photo (its noisy centre would tilt the similarity).
  const auto others = [&](Reconstruction model) {
    model.images.pop_back();
    model.RebuildIndex();
    return model;
  };
  const PoseComparison before = ComparePoses(others(noisy), others(truth));
  const PoseComparison after = ComparePoses(others(refined), others(truth));
  std::printf("one observation: %s, moved %.3g deg; the others' median rotation error %.3g -> "
              "%.3g deg\n%s",
              change.fixed ? "fixed" : "free", change.rotation_deg, before.median_rotation_deg,
              after.median_rotation_deg, warnings.c_str());
  EXPECT_TRUE(change.fixed);
  EXPECT_EQ(change.rotation_deg, 0.0);
  EXPECT_NE(warnings.find(lonely.name + ": 1 sparse-point observations"), std::string::npos)
      << warnings;
  EXPECT_LT(after.median_rotation_deg * 50.0, before.median_rotation_deg);
  // Freeing a pose on fewer observations than its 6 degrees of freedom need is refused.
  RefineOptions loose = SparseOnly();
  loose.min_observations = 1;
  std::string why;
  EXPECT_FALSE(loose.Validate(&why));
  std::printf("min_observations = 1 refused: %s\n", why.c_str());
  EXPECT_NE(why.find("6 degrees of freedom"), std::string::npos) << why;
  loose.min_observations = 3;
  EXPECT_TRUE(loose.Validate(&why));
}

TEST(StabilityRefine, PointsAtInfinityLikeDepth) {
  for (const double far : {1e4, 1e8, 1e12}) {
    const Reconstruction truth = MakeScene(8, 150, 40, far);
    Reconstruction still;
    Refine(truth, &still);
    ASSERT_TRUE(AllFinite(still));
    const Change change = LargestChange(truth, still);
    const Reconstruction noisy = WithPoseNoise(truth, 0.5, 0.01, 3.0);
    Reconstruction refined;
    const RefineReport report = Refine(noisy, &refined);
    ASSERT_TRUE(AllFinite(refined));
    const PoseComparison before = ComparePoses(noisy, truth);
    const PoseComparison after = ComparePoses(refined, truth);
    std::printf("40 points at %.0e: noise-free moves %.3g deg / %.3g; noisy median rotation "
                "error %.3g -> %.3g deg, centre %.3g -> %.3g (%d iterations: %s)\n",
                far, change.rotation_deg, change.center, before.median_rotation_deg,
                after.median_rotation_deg, before.median_center_error, after.median_center_error,
                report.stages.back().iterations, report.stages.back().termination.c_str());
    EXPECT_LT(change.rotation_deg, 1e-6) << far;
    EXPECT_LT(change.center, 1e-6) << far;
    // Every depth converges fully. At 1e12 the far points' Jacobian columns are ~1e-10 of the
    // near ones'; stepped in model units, Levenberg-Marquardt's damping held them to about a
    // trust radius per iteration and the solve ended on its function tolerance after 2
    // iterations at 0.331 -> 0.0139 deg. Stepped in units of their distance (ScaledPointManifold,
    // cost_functions.h) they converge as near points do: 0.331 -> 8.3e-11 deg in 4 iterations.
    EXPECT_LT(after.median_rotation_deg * 1e6, before.median_rotation_deg) << far;
    EXPECT_LT(after.median_center_error * 1e6, before.median_center_error) << far;
  }
}

TEST(StabilityRefine, SceneTranslatedBy1e6ConvergesLikeAtTheOrigin) {
  const Reconstruction truth = MakeScene(8, 150, 0, 0.0);
  const Reconstruction noisy = WithPoseNoise(truth, 0.5, 0.01, 3.0);
  Reconstruction at_origin;
  Refine(noisy, &at_origin);
  const PoseComparison reference = ComparePoses(at_origin, truth);
  for (const double t : {1e6, 1e7}) {
    const glm::dvec3 offset = t * glm::dvec3(0.6, -0.48, 0.64);
    const Reconstruction far_truth = Translated(truth, offset);
    Reconstruction refined;
    const RefineReport report = Refine(Translated(noisy, offset), &refined);
    ASSERT_TRUE(AllFinite(refined));
    const PoseComparison after = ComparePoses(refined, far_truth);
    std::printf("translated by %.0e: median rotation error %.3g deg (at the origin %.3g), centre "
                "%.3g (%.3g); reprojection RMS %.3g px\n",
                t, after.median_rotation_deg, reference.median_rotation_deg,
                after.median_center_error, reference.median_center_error,
                report.after.reprojection_rms_pixels);
    EXPECT_NEAR(after.median_rotation_deg, reference.median_rotation_deg,
                1e-3 * reference.median_rotation_deg + 1e-7);
    EXPECT_NEAR(after.median_center_error, reference.median_center_error,
                1e-3 * reference.median_center_error + 1e-7);
    EXPECT_LT(report.after.reprojection_rms_pixels, 1e-3);
  }
}

}  // namespace
}  // namespace vdtm
