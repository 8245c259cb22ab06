#include "refine/similarity.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <unordered_map>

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
  if (from.size() != to.size() || from.size() < 3) return std::nullopt;
  Eigen::Matrix3Xd a(3, from.size()), b(3, to.size());
  for (size_t i = 0; i < from.size(); ++i) {
    a.col(static_cast<Eigen::Index>(i)) << from[i].x, from[i].y, from[i].z;
    b.col(static_cast<Eigen::Index>(i)) << to[i].x, to[i].y, to[i].z;
  }
  // Eigen::umeyama implements Umeyama's closed form (with the reflection correction).
  const Eigen::Vector3d mean_a = a.rowwise().mean();
  const Eigen::Matrix3Xd centred = a.colwise() - mean_a;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(centred * centred.transpose());
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv(1) > 1e-12 * sv(0))) return std::nullopt;
  const Eigen::Matrix4d m = Eigen::umeyama(a, b, true);
  const Eigen::Matrix3d sr = m.topLeftCorner<3, 3>();
  const double scale = std::cbrt(sr.determinant());
  if (!(scale > 0.0) || !std::isfinite(scale)) return std::nullopt;
  const Eigen::Quaterniond q(Eigen::Matrix3d(sr / scale));
  Similarity3d s;
  s.scale = scale;
  s.rotation = glm::normalize(glm::dquat(q.w(), q.x(), q.y(), q.z()));
  s.translation = glm::dvec3(m(0, 3), m(1, 3), m(2, 3));
  return s;
}

double RotationAngleDegrees(const glm::dquat& a, const glm::dquat& b) {
  const glm::dquat d = glm::normalize(b * glm::conjugate(a));
  const double w = std::min(1.0, std::abs(d.w));
  const double xyz = std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
  return 2.0 * std::atan2(xyz, w) * 180.0 / 3.14159265358979323846;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double m = values[mid];
  if (values.size() % 2 == 0) {
    m = 0.5 *
        (m + *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}

PoseComparison ComparePoses(const Reconstruction& estimate, const Reconstruction& truth) {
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
  const std::optional<Similarity3d> truth_from_estimate = FitSimilarity(from, to);
  if (!truth_from_estimate) return result;
  for (size_t i = 0; i < est.size(); ++i) {
    // Rotations: cam_from_truth = cam_from_estimate * estimate_from_truth.
    const glm::dquat cam_from_truth =
        est[i]->cam_from_world.rotation * glm::conjugate(truth_from_estimate->rotation);
    result.rotation_deg.push_back(
        RotationAngleDegrees(cam_from_truth, tru[i]->cam_from_world.rotation));
    result.centre_error.push_back(glm::length(*truth_from_estimate * from[i] - to[i]));
  }
  result.median_rotation_deg = Median(result.rotation_deg);
  result.median_centre_error = Median(result.centre_error);
  return result;
}

}  // namespace vdtm
