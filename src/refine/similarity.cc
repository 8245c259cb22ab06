#include "refine/similarity.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/numbers.h"
#include "core/statistics.h"

namespace vdtm {

Similarity3d Similarity3d::Inverse() const {
  Similarity3d inverse;
  inverse.scale = 1.0 / scale;
  inverse.rotation = glm::conjugate(rotation);
  inverse.translation = -(inverse.scale * (inverse.rotation * translation));
  return inverse;
}

std::optional<Similarity3d> FitSimilarity(const std::vector<glm::dvec3>& from,
                                          const std::vector<glm::dvec3>& to) {
  return FitSimilarityWeighted(from, to, std::vector<double>(from.size(), 1.0));
}

std::optional<Similarity3d> FitSimilarityWeighted(const std::vector<glm::dvec3>& from,
                                                  const std::vector<glm::dvec3>& to,
                                                  const std::vector<double>& weight) {
  if (from.size() != to.size() || weight.size() != from.size() || from.size() < 3) {
    return std::nullopt;
  }
  // Umeyama 1991, eqs. 34-42, with every sum weighted.
  double total = 0.0;
  Eigen::Vector3d mean_a = Eigen::Vector3d::Zero(), mean_b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    if (!(weight[i] >= 0.0)) return std::nullopt;
    total += weight[i];
    mean_a += weight[i] * Eigen::Vector3d(from[i].x, from[i].y, from[i].z);
    mean_b += weight[i] * Eigen::Vector3d(to[i].x, to[i].y, to[i].z);
  }
  if (!(total > 0.0)) return std::nullopt;
  mean_a /= total;
  mean_b /= total;
  Eigen::Matrix3d cov_aa = Eigen::Matrix3d::Zero(), cov_ba = Eigen::Matrix3d::Zero();
  double var_a = 0.0;
  for (size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector3d a = Eigen::Vector3d(from[i].x, from[i].y, from[i].z) - mean_a;
    const Eigen::Vector3d b = Eigen::Vector3d(to[i].x, to[i].y, to[i].z) - mean_b;
    cov_aa += weight[i] * a * a.transpose();
    cov_ba += weight[i] * b * a.transpose();
    var_a += weight[i] * a.squaredNorm();
  }
  cov_aa /= total;
  cov_ba /= total;
  var_a /= total;
  // Collinear (or coincident) points leave the rotation about their line open.
  const Eigen::JacobiSVD<Eigen::Matrix3d> spread(cov_aa);
  const Eigen::Vector3d sv = spread.singularValues();
  if (!(sv(1) > 1e-12 * sv(0))) return std::nullopt;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov_ba, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d = Eigen::Vector3d::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) d(2) = -1.0;  // reflection
  const Eigen::Matrix3d r = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  const double scale = svd.singularValues().dot(d) / var_a;
  if (!(scale > 0.0) || !std::isfinite(scale)) return std::nullopt;
  const Eigen::Quaterniond q(r);
  Similarity3d s;
  s.scale = scale;
  s.rotation = glm::normalize(glm::dquat(q.w(), q.x(), q.y(), q.z()));
  const Eigen::Vector3d t = mean_b - scale * (r * mean_a);
  s.translation = glm::dvec3(t(0), t(1), t(2));
  return s;
}

std::optional<RobustSimilarityFit> FitSimilarityRobust(const std::vector<glm::dvec3>& from,
                                                       const std::vector<glm::dvec3>& to) {
  std::optional<Similarity3d> fit = FitSimilarity(from, to);
  if (!fit) return std::nullopt;
  RobustSimilarityFit result;
  std::vector<double> residuals(from.size()), weights(from.size());
  const auto measure = [&](const Similarity3d& s) {
    for (size_t i = 0; i < from.size(); ++i) residuals[i] = glm::length(s * from[i] - to[i]);
    return Median(residuals);
  };
  double median = measure(*fit);
  // 20 reweightings at most; Cauchy IRLS settles in a few when most pairs agree.
  for (int iteration = 0; iteration < 20; ++iteration) {
    const double scale = 1.4826 * median;
    if (!(scale > 0.0)) break;  // exact agreement: nothing to down-weight
    result.residual_scale = scale;
    for (size_t i = 0; i < from.size(); ++i) {
      const double u = residuals[i] / scale;
      weights[i] = 1.0 / (1.0 + u * u);
    }
    const std::optional<Similarity3d> next = FitSimilarityWeighted(from, to, weights);
    if (!next) break;
    fit = next;
    const double previous = median;
    median = measure(*fit);
    if (std::abs(previous - median) <= 1e-9 * previous) break;
  }
  result.b_from_a = *fit;
  result.median_residual = median;
  return result;
}

double RotationAngleDegrees(const glm::dquat& a, const glm::dquat& b) {
  const glm::dquat d = glm::normalize(b * glm::conjugate(a));
  const double w = std::min(1.0, std::abs(d.w));
  const double xyz = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  return 2.0 * std::atan2(xyz, w) * 180.0 / kPi;
}

PoseComparison ComparePoses(const Reconstruction& estimate, const Reconstruction& truth,
                            PoseFrame frame) {
  std::unordered_map<std::string, const Image*> by_name;
  for (const Image& image : truth.images) by_name[image.name] = &image;
  std::vector<const Image*> est, tru;
  std::vector<glm::dvec3> from, to;
  for (const Image& image : estimate.images) {
    const auto it = by_name.find(image.name);
    if (it == by_name.end()) continue;
    est.push_back(&image);
    tru.push_back(it->second);
    from.push_back(image.CenterInWorld());
    to.push_back(it->second->CenterInWorld());
  }
  PoseComparison result;
  result.matched = est.size();
  const std::optional<Similarity3d> truth_from_estimate =
      frame == PoseFrame::kAligned ? FitSimilarity(from, to) : Similarity3d{};
  if (!truth_from_estimate) return result;
  for (size_t i = 0; i < est.size(); ++i) {
    // Rotations: cam_from_truth = cam_from_estimate * estimate_from_truth.
    const glm::dquat cam_from_truth =
        est[i]->cam_from_world.rotation * glm::conjugate(truth_from_estimate->rotation);
    result.rotation_deg.push_back(
        RotationAngleDegrees(cam_from_truth, tru[i]->cam_from_world.rotation));
    result.center_error.push_back(glm::length(*truth_from_estimate * from[i] - to[i]));
  }
  result.median_rotation_deg = Median(result.rotation_deg);
  result.median_center_error = Median(result.center_error);
  return result;
}

}  // namespace vdtm
