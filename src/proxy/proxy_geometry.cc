#include "proxy/proxy_geometry.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Eigenvalues>

#include "core/error.h"

namespace vdtm {

SymmetricEigen3 EigenSymmetric3(const glm::dmat3& matrix) {
  // glm is column-major, Eigen indexes (row, column); the average makes the input exactly
  // symmetric, which the solver assumes.
  Eigen::Matrix3d a;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a(r, c) = 0.5 * (matrix[c][r] + matrix[r][c]);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(a);
  SymmetricEigen3 result;
  for (int i = 0; i < 3; ++i) {
    result.eigenvalues[i] = solver.eigenvalues()(i);
    const Eigen::Vector3d v = solver.eigenvectors().col(i);
    result.eigenvectors[i] = glm::normalize(glm::dvec3(v(0), v(1), v(2)));
  }
  return result;
}

Plane FitPlaneLeastSquares(const std::vector<glm::dvec3>& points, const std::vector<double>& weights,
                           double* rms_residual) {
  VDTM_CHECK(points.size() == weights.size());
  double total = 0.0;
  glm::dvec3 mean(0.0);
  for (size_t i = 0; i < points.size(); ++i) {
    total += weights[i];
    mean += weights[i] * points[i];
  }
  VDTM_CHECK_MSG(total > 0.0, "plane fit with zero total weight");
  mean /= total;
  glm::dmat3 scatter(0.0);
  for (size_t i = 0; i < points.size(); ++i) {
    const glm::dvec3 d = points[i] - mean;
    scatter += weights[i] * glm::outerProduct(d, d);
  }
  const SymmetricEigen3 eigen = EigenSymmetric3(scatter / total);
  Plane plane;
  plane.normal = eigen.eigenvectors[0];
  plane.offset = glm::dot(plane.normal, mean);
  if (rms_residual) *rms_residual = std::sqrt(std::max(0.0, eigen.eigenvalues[0]));
  return plane;
}

double Rectangle::Distance(const glm::dvec3& point) const {
  const glm::dvec3 d = point - center;
  const double s = std::max(0.0, std::abs(glm::dot(d, u)) - half_size.x);
  const double t = std::max(0.0, std::abs(glm::dot(d, v)) - half_size.y);
  const double h = glm::dot(d, Normal());
  return std::sqrt(s * s + t * t + h * h);
}

std::array<glm::dvec3, 4> Rectangle::Corners() const {
  const glm::dvec3 su = half_size.x * u, tv = half_size.y * v;
  return {center - su - tv, center + su - tv, center + su + tv, center - su + tv};
}

double OrientedBox::SurfaceArea() const {
  const glm::dvec3& e = half_size;
  return 8.0 * (e.x * e.y + e.y * e.z + e.x * e.z);
}

double OrientedBox::SurfaceDistance(const glm::dvec3& point) const {
  const glm::dvec3 d = point - center;
  const glm::dvec3 q(std::abs(glm::dot(d, axes[0])), std::abs(glm::dot(d, axes[1])),
                     std::abs(glm::dot(d, axes[2])));
  const glm::dvec3 outside = glm::max(q - half_size, glm::dvec3(0.0));
  if (outside.x > 0.0 || outside.y > 0.0 || outside.z > 0.0) return glm::length(outside);
  const glm::dvec3 inside = half_size - q;
  return std::min({inside.x, inside.y, inside.z});
}

std::array<Rectangle, 6> OrientedBox::Faces() const {
  std::array<Rectangle, 6> faces;
  for (int axis = 0; axis < 3; ++axis) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;  // axes[i] × axes[j] = axes[axis]
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? -1.0 : 1.0;
      Rectangle& face = faces[2 * axis + side];
      face.center = center + sign * half_size[axis] * axes[axis];
      // u × v must equal sign·axes[axis]: swap the in-plane axes on the negative side.
      face.u = side == 1 ? axes[i] : axes[j];
      face.v = side == 1 ? axes[j] : axes[i];
      face.half_size = side == 1 ? glm::dvec2(half_size[i], half_size[j])
                                 : glm::dvec2(half_size[j], half_size[i]);
    }
  }
  return faces;
}

}  // namespace vdtm
