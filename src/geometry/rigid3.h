// Rigid transforms named by frame: b_from_a maps a point expressed in frame a into frame b.
// Rotations are unit quaternions (GLM stores w, x, y, z; COLMAP writes qw qx qy qz).
#pragma once

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

namespace vdtm {

struct Rigid3d {
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};  // (w, x, y, z)
  glm::dvec3 translation{0.0};

  glm::dvec3 operator*(const glm::dvec3& point) const { return rotation * point + translation; }
  // a_from_b = (b_from_a)^-1
  Rigid3d Inverse() const {
    const glm::dquat inv = glm::conjugate(rotation);
    return {inv, -(inv * translation)};
  }
  glm::dmat3 RotationMatrix() const { return glm::mat3_cast(rotation); }
};

// c_from_a = c_from_b * b_from_a
inline Rigid3d operator*(const Rigid3d& c_from_b, const Rigid3d& b_from_a) {
  return {c_from_b.rotation * b_from_a.rotation, c_from_b.rotation * b_from_a.translation + c_from_b.translation};
}

}  // namespace vdtm
