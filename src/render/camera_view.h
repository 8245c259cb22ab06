// Rendering the view of a COLMAP camera of any model: pinhole cameras directly, distorted ones
// on a pinhole canvas, then resampled into the camera (camera_warp.h).
#pragma once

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

// Renders the view of `camera` at `cam_from_world`. Pinhole cameras are rendered directly at
// `width` x `height` (0: the camera's size; the intrinsics scale with the size); distorted ones
// on an enclosing pinhole canvas, resampled into the camera, then resized if asked.
ViewRender RenderCameraView(const Renderer& renderer, const Camera& camera,
                            const Rigid3d& cam_from_world, int width, int height,
                            const std::vector<bool>& enabled = {});

}  // namespace vdtm
