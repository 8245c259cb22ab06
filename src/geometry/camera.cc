#include "geometry/camera.h"

#include <cmath>

#include "core/error.h"

namespace vdtm {
namespace {

// True if the model is known and params has exactly its parameter count.
bool HasValidParams(const Camera& camera) {
  const int n = CameraModelNumParams(camera.model);
  return n > 0 && camera.params.size() == static_cast<size_t>(n);
}

const CameraModelInfo& CheckedModel(const Camera& camera) {
  VDTM_CHECK_MSG(HasValidParams(camera),
                 "camera " + std::to_string(camera.camera_id) + " has model id " +
                     std::to_string(static_cast<int>(camera.model)) + " with " +
                     std::to_string(camera.params.size()) + " parameters");
  return GetCameraModel(camera.model);
}

}  // namespace

std::optional<glm::dvec2> Camera::ImageFromCam(const glm::dvec3& point_in_cam) const {
  if (!HasValidParams(*this)) return std::nullopt;
  const double point[3] = {point_in_cam.x, point_in_cam.y, point_in_cam.z};
  double pixel[2];
  if (!ImageFromCamT(model, params.data(), point, pixel)) return std::nullopt;
  if (!std::isfinite(pixel[0]) || !std::isfinite(pixel[1])) return std::nullopt;
  return glm::dvec2(pixel[0], pixel[1]);
}

std::optional<glm::dvec3> Camera::CamFromImage(const glm::dvec2& pixel) const {
  if (!HasValidParams(*this)) return std::nullopt;
  double u = 0.0;
  double v = 0.0;
  if (!CamFromImageModel(model, params.data(), pixel.x, pixel.y, &u, &v)) return std::nullopt;
  return glm::dvec3(u, v, 1.0);
}

double Camera::MeanFocalLength() const {
  const CameraModelInfo& info = CheckedModel(*this);
  double sum = 0.0;
  for (const int idx : info.focal_idxs) sum += params[static_cast<size_t>(idx)];
  return sum / static_cast<double>(info.focal_idxs.size());
}

double Camera::PrincipalPointX() const {
  return params[static_cast<size_t>(CheckedModel(*this).pp_idxs[0])];
}

double Camera::PrincipalPointY() const {
  return params[static_cast<size_t>(CheckedModel(*this).pp_idxs[1])];
}

}  // namespace vdtm
