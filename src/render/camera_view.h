// Rendering the view of a COLMAP camera of any model: pinhole cameras directly, distorted ones
// on a pinhole canvas, then resampled into the camera (camera_warp.h).
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "core/image.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "render/renderer.h"

namespace vdtm {

struct ViewRender {
  FloatImage rgba;      // linear RGB + alpha at the requested size
  FloatImage environment;  // RenderOptions::environment: the background (environment.h), same size
  RenderResult result;  // on the (pinhole) canvas the renderer drew
};

struct DistortedOutputPlan;

// The last plan made for a distorted camera's view (camera_warp.h), for the next view of the
// same camera at the same size: planning inverts the camera model at every output pixel, which
// the views of one camera (eval's, bench's repeats) need only once. Holds one plan; thread-safe.
class CameraViewPlans {
 public:
  std::shared_ptr<const DistortedOutputPlan> For(const Camera& camera);

 private:
  std::mutex mutex_;
  Camera camera_;
  std::shared_ptr<const DistortedOutputPlan> plan_;
};

// Renders the view of `camera` at `cam_from_world`. Pinhole cameras are rendered directly at
// `width` x `height` (0: the camera's size; the intrinsics scale with the size); distorted ones
// on an enclosing pinhole canvas, resampled into the camera, then resized if asked; `plans`
// (may be null) keeps their plan for the next view.
ViewRender RenderCameraView(const Renderer& renderer, const Camera& camera,
                            const Rigid3d& cam_from_world, int width, int height,
                            const std::vector<bool>& enabled = {},
                            CameraViewPlans* plans = nullptr);

}  // namespace vdtm
