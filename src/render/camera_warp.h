// Output in a distorted camera: the renderer works on ideal pinholes, so a view of a distorted
// COLMAP camera is rendered on a pinhole canvas that contains all of its pixel rays and then
// resampled through the model's exact inverse (Camera::CamFromImage per output pixel).
#pragma once

#include <vector>

#include "core/image.h"
#include "geometry/camera.h"
#include "geometry/pinhole.h"

namespace vdtm {

struct DistortedOutputPlan {
  PinholeIntrinsics canvas;  // same focal length, enlarged to hold every ray of the camera
  std::vector<float> map_x;  // canvas x per output pixel (cv::remap convention), < 0 where none
  std::vector<float> map_y;
  int width = 0;  // the camera's size
  int height = 0;
};

// The canvas is limited to 3x the camera's size per axis (fisheye rays near 90 degrees are cut).
DistortedOutputPlan PlanDistortedOutput(const Camera& camera);

// Bilinear resampling of a canvas image (any channel count) into the camera's frame; pixels
// without a preimage are 0 in every channel (transparent).
FloatImage ResampleToCamera(const FloatImage& canvas_image, const DistortedOutputPlan& plan);

}  // namespace vdtm
