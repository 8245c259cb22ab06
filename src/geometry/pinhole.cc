#include "geometry/pinhole.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "geometry/camera.h"

namespace vdtm {

PinholeIntrinsics PinholeIntrinsics::Resized(int new_width, int new_height) const {
  VDTM_CHECK(new_width > 0 && new_height > 0);
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  return {fx * sx, fy * sy, cx * sx, cy * sy, new_width, new_height};
}

PinholeIntrinsics PinholeIntrinsics::FitWithin(int max_dimension) const {
  const int largest = std::max(width, height);
  if (max_dimension <= 0 || largest <= max_dimension) return *this;
  const double s = static_cast<double>(max_dimension) / largest;
  return Resized(std::max(1, static_cast<int>(std::lround(width * s))),
                 std::max(1, static_cast<int>(std::lround(height * s))));
}

bool IsPinholeModel(const Camera& camera) {
  return camera.model == CameraModelId::kSimplePinhole || camera.model == CameraModelId::kPinhole;
}

PinholeIntrinsics IdealPinholeOf(const Camera& camera) {
  // Parameter layouts as in geometry/camera_models.h: models with one focal length start
  // f, cx, cy; the others fx, fy, cx, cy.
  PinholeIntrinsics k;
  k.width = static_cast<int>(camera.width);
  k.height = static_cast<int>(camera.height);
  const std::vector<double>& p = camera.params;
  switch (camera.model) {
    case CameraModelId::kSimplePinhole:
    case CameraModelId::kSimpleRadial:
    case CameraModelId::kRadial:
    case CameraModelId::kSimpleRadialFisheye:
    case CameraModelId::kRadialFisheye:
      VDTM_CHECK(p.size() >= 3);
      k.fx = k.fy = p[0];
      k.cx = p[1];
      k.cy = p[2];
      break;
    default:
      VDTM_CHECK(p.size() >= 4);
      k.fx = p[0];
      k.fy = p[1];
      k.cx = p[2];
      k.cy = p[3];
      break;
  }
  return k;
}

Rigid3d LookAt(const glm::dvec3& center, const glm::dvec3& target, const glm::dvec3& up) {
  const glm::dvec3 z = glm::normalize(target - center);
  const glm::dvec3 x = glm::normalize(glm::cross(-up, z));
  VDTM_CHECK(std::isfinite(x.x));
  const glm::dvec3 y = glm::cross(z, x);
  // Rows of R are the camera axes in world coordinates; glm is column-major.
  glm::dmat3 r;
  for (int j = 0; j < 3; ++j) {
    r[j][0] = x[j];
    r[j][1] = y[j];
    r[j][2] = z[j];
  }
  Rigid3d cam_from_world;
  cam_from_world.rotation = glm::normalize(glm::quat_cast(r));
  cam_from_world.translation = -(r * center);
  return cam_from_world;
}

}  // namespace vdtm
