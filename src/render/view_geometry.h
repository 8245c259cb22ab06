// The float geometry the render loops use: a re-centred frame and an ideal pinhole camera
// (geometry/pinhole.h) expressed in that frame. COLMAP scenes may be geo-registered (coordinates
// ~1e6 m), so every world point is first re-centred in double (local = world - origin) and only
// then cast to float; a float then carries ~7 significant digits of the *scene's* extent, not of
// its offset.
// Pixel convention (COLMAP): the upper-left pixel's centre is (0.5, 0.5).
#pragma once

#include <glm/glm.hpp>

#include "geometry/pinhole.h"  // ViewCamera holds PinholeIntrinsics
#include "geometry/rigid3.h"

namespace vdtm {

// local = world - origin.
struct LocalFrame {
  glm::dvec3 origin{0.0};

  glm::vec3 ToLocal(const glm::dvec3& point_in_world) const {
    return glm::vec3(point_in_world - origin);
  }
};

// A pinhole camera in the local frame, with its float matrices precomputed for inner loops.
struct ViewCamera {
  PinholeIntrinsics intrinsics;
  glm::mat3 rotation{1.0f};     // cam_from_local rotation (= cam_from_world rotation)
  glm::vec3 translation{0.0f};  // cam_from_local translation
  glm::vec3 center{0.0f};       // camera centre in the local frame
  // Rows of P = K [R | t]: pixel homogeneous coordinates of a local point are
  // (row0 . (p,1), row1 . (p,1), row2 . (p,1)), the last being the camera depth z.
  glm::vec4 projection_rows[3];

  static ViewCamera Make(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                         const LocalFrame& frame);

  glm::vec3 CamFromLocal(const glm::vec3& point_in_local) const {
    return rotation * point_in_local + translation;
  }
  glm::vec3 LocalFromCam(const glm::vec3& point_in_cam) const {
    return glm::transpose(rotation) * (point_in_cam - translation);
  }
};

}  // namespace vdtm
