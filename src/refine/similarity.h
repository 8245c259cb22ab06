// Similarity transforms (scale, rotation, translation) between two frames: the closed-form
// least-squares fit of corresponding points (Umeyama 1991, "Least-squares estimation of
// transformation parameters between two point patterns"), and the comparison of two models'
// poses after such a fit (how refinement is judged against a synthetic capture's truth).
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <optional>
#include <vector>

#include "scene/reconstruction.h"

namespace vdtm {

// b_from_a(p) = scale * (rotation * p) + translation.
struct Similarity3d {
  double scale = 1.0;
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
  glm::dvec3 translation{0.0};

  glm::dvec3 operator*(const glm::dvec3& p) const { return scale * (rotation * p) + translation; }
  Similarity3d Inverse() const;
};

// The similarity minimising sum |b_from_a * from[i] - to[i]|^2. nullopt for fewer than 3 points
// or (numerically) collinear ones.
std::optional<Similarity3d> FitSimilarity(const std::vector<glm::dvec3>& from,
                                          const std::vector<glm::dvec3>& to);
// The same minimising sum weight[i] |b_from_a * from[i] - to[i]|^2 (weights >= 0; Umeyama's
// closed form with weighted means and cross-covariance).
std::optional<Similarity3d> FitSimilarityWeighted(const std::vector<glm::dvec3>& from,
                                                  const std::vector<glm::dvec3>& to,
                                                  const std::vector<double>& weight);

// A robust fit: iteratively reweighted least squares with Cauchy weights 1 / (1 + (r / s)^2) of
// the residuals r, s = 1.4826 x their median (the MAD scale of a normal distribution), so that a
// minority of pairs far off (points dragged by outlier observations) barely tilts the result.
struct RobustSimilarityFit {
  Similarity3d b_from_a;
  double residual_scale = 0.0;    // s of the last iteration, b's units
  double median_residual = 0.0;   // median |b_from_a * from[i] - to[i]|, b's units
};
std::optional<RobustSimilarityFit> FitSimilarityRobust(const std::vector<glm::dvec3>& from,
                                                       const std::vector<glm::dvec3>& to);

// Angle of the rotation taking a to b, degrees.
double RotationAngleDegrees(const glm::dquat& a, const glm::dquat& b);

// Pose errors of `estimate` against `truth`, images matched by name, by default after the
// similarity that best maps the estimate's camera centres onto the truth's (the gauge of a
// reconstruction is arbitrary). Centre errors are in the truth's units.
struct PoseComparison {
  std::vector<double> rotation_deg;
  std::vector<double> center_error;
  double median_rotation_deg = 0.0;
  double median_center_error = 0.0;
  size_t matched = 0;
};
// kAligned compares after the similarity; kAsGiven in the truth's own frame, which is what a
// renderer on the truth's proxy sees (a refinement must not move the whole rig, refine.h).
enum class PoseFrame { kAligned, kAsGiven };
PoseComparison ComparePoses(const Reconstruction& estimate, const Reconstruction& truth,
                            PoseFrame frame = PoseFrame::kAligned);

}  // namespace vdtm
