#include "render/camera_view.h"

#include <cmath>

#include "core/image_cv.h"
#include "render/camera_warp.h"

namespace vdtm {

std::shared_ptr<const DistortedOutputPlan> CameraViewPlans::For(const Camera& camera) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (plan_ == nullptr || !SameCalibration(camera_, camera)) {
    plan_ = std::make_shared<const DistortedOutputPlan>(PlanDistortedOutput(camera));
    camera_ = camera;
  }
  return plan_;
}

ViewRender RenderCameraView(const Renderer& renderer, const Camera& camera,
                            const Rigid3d& cam_from_world, int width, int height,
                            const std::vector<bool>& enabled, CameraViewPlans* plans) {
  ViewRender out;
  const PinholeIntrinsics k = IdealPinholeOf(camera);
  if (width <= 0 || height <= 0) {
    width = k.width;
    height = k.height;
  }
  if (IsPinholeModel(camera)) {
    out.result = renderer.Render(k.Resized(width, height), cam_from_world, enabled);
    out.rgba = out.result.color;
    out.environment = out.result.environment;
    return out;
  }
  // A distorted camera at another size: its focal length(s) and principal point scale with the
  // image, the distortion (defined on normalised coordinates) stays, so the resampling is exact
  // at the output size. Unequal x/y scales are taken by the focal lengths of two-focal models;
  // single-focal models are rendered at the camera's size and resized.
  Camera sized = camera;
  const double sx = static_cast<double>(width) / k.width, sy = static_cast<double>(height) / k.height;
  const bool single_focal = CameraModelHasSingleFocal(camera.model);
  if (!single_focal || std::abs(sx - sy) < 1e-9) {
    if (single_focal) {
      sized.params[0] *= sx;
      sized.params[1] *= sx;
      sized.params[2] *= sy;
    } else {
      sized.params[0] *= sx;
      sized.params[1] *= sy;
      sized.params[2] *= sx;
      sized.params[3] *= sy;
    }
    sized.width = static_cast<uint64_t>(width);
    sized.height = static_cast<uint64_t>(height);
  }
  const std::shared_ptr<const DistortedOutputPlan> planned =
      plans != nullptr ? plans->For(sized)
                       : std::make_shared<const DistortedOutputPlan>(PlanDistortedOutput(sized));
  const DistortedOutputPlan& plan = *planned;
  out.result = renderer.Render(plan.canvas, cam_from_world, enabled);
  const auto to_output = [&](const FloatImage& canvas) {
    FloatImage image = ResampleToCamera(canvas, plan);
    if (width != plan.width || height != plan.height) image = ResizeArea(image, width, height);
    return image;
  };
  out.rgba = to_output(out.result.color);
  if (!out.result.environment.data.empty()) out.environment = to_output(out.result.environment);
  return out;
}

}  // namespace vdtm
