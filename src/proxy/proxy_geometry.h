// The primitives a proxy is made of (Debevec 1996, "Modeling and Rendering Architecture from
// Photographs", ch. 5: a few parameterised blocks instead of a dense mesh): infinite planes while
// they are being found, bounded rectangles and oriented boxes once they are kept. All in world
// coordinates (double: COLMAP scenes may be geo-registered; callers re-centre first).
#pragma once

#include <array>
#include <vector>

#include <glm/glm.hpp>

namespace vdtm {

// n·x = offset, |n| = 1.
struct Plane {
  glm::dvec3 normal{0.0, 0.0, 1.0};
  double offset = 0.0;

  double SignedDistance(const glm::dvec3& point) const { return glm::dot(normal, point) - offset; }
};

// Eigen-decomposition of a symmetric 3x3 matrix: Eigen's closed form
// (SelfAdjointEigenSolver::computeDirect: the characteristic cubic solved trigonometrically,
// eigenvectors from cross products, repeated eigenvalues handled). Eigenvalues ascending;
// eigenvectors[i] is the unit vector of eigenvalues[i].
struct SymmetricEigen3 {
  glm::dvec3 eigenvalues{0.0};
  std::array<glm::dvec3, 3> eigenvectors{};
};
SymmetricEigen3 EigenSymmetric3(const glm::dmat3& matrix);

// Weighted least-squares plane (total least squares: the normal is the eigenvector of the
// weighted scatter matrix with the smallest eigenvalue). `points` and `weights` have equal size;
// VDTM_CHECKs that the total weight is positive.
Plane FitPlaneLeastSquares(const std::vector<glm::dvec3>& points, const std::vector<double>& weights,
                           double* rms_residual = nullptr);

// A rectangle in a plane: centre + s·u + t·v with |s| <= half_size.x, |t| <= half_size.y;
// normal = u × v is its front (the side the cameras see).
struct Rectangle {
  glm::dvec3 center{0.0};
  glm::dvec3 u{1.0, 0.0, 0.0};
  glm::dvec3 v{0.0, 1.0, 0.0};
  glm::dvec2 half_size{0.0};

  glm::dvec3 Normal() const { return glm::cross(u, v); }
  double Area() const { return 4.0 * half_size.x * half_size.y; }
  // Euclidean distance from `point` to the closed rectangle.
  double Distance(const glm::dvec3& point) const;
  // Corners counter-clockwise seen from the front: (-,-), (+,-), (+,+), (-,+).
  std::array<glm::dvec3, 4> Corners() const;
};

// An oriented box: centre + Σ axes[i]·q_i with |q_i| <= half_size[i]; axes orthonormal and
// right-handed.
struct OrientedBox {
  glm::dvec3 center{0.0};
  std::array<glm::dvec3, 3> axes{glm::dvec3(1, 0, 0), glm::dvec3(0, 1, 0), glm::dvec3(0, 0, 1)};
  glm::dvec3 half_size{0.0};

  double SurfaceArea() const;
  // Euclidean distance from `point` to the box's surface (inside points too).
  double SurfaceDistance(const glm::dvec3& point) const;
  // The six faces with their fronts facing outwards, in the order -a0, +a0, -a1, +a1, -a2, +a2.
  std::array<Rectangle, 6> Faces() const;
};

}  // namespace vdtm
