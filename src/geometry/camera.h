// A COLMAP camera: model, image size in pixels and the model's parameter vector, laid out as in
// COLMAP 3.8 (src/base/camera_models.h). Pixel convention: the upper-left pixel's *centre* is at
// (0.5, 0.5); the image spans [0, width] x [0, height].
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "geometry/camera_models.h"

namespace vdtm {

struct Camera {
  uint32_t camera_id = 0;
  CameraModelId model = CameraModelId::kPinhole;
  uint64_t width = 0;
  uint64_t height = 0;
  std::vector<double> params;

  // Pixel of a point given in this camera's frame (x right, y down, z forward), with distortion.
  // nullopt when the point is not in front of the camera (z <= 0) or the model cannot project it.
  std::optional<glm::dvec2> ImageFromCam(const glm::dvec3& point_in_cam) const;
  // Viewing ray through a pixel, as a point on the z = 1 plane (x, y, 1). nullopt where the
  // iterative undistortion does not converge.
  std::optional<glm::dvec3> CamFromImage(const glm::dvec2& pixel) const;

  double MeanFocalLength() const;
  double PrincipalPointX() const;
  double PrincipalPointY() const;
};

// The same model, image size and parameters (whatever the ids): the same pixels for every ray.
inline bool SameCalibration(const Camera& a, const Camera& b) {
  return a.model == b.model && a.width == b.width && a.height == b.height && a.params == b.params;
}

}  // namespace vdtm
