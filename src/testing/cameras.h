// Test support (header-only, for tests and benchmarks only): cameras of every COLMAP model.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "geometry/camera.h"

namespace vdtm::testing {

// A camera of `model` with `params` (COLMAP's order), width x height pixels, id 1.
inline Camera MakeCamera(CameraModelId model, std::vector<double> params, uint64_t width = 640,
                         uint64_t height = 480) {
  Camera camera;
  camera.camera_id = 1;
  camera.model = model;
  camera.width = width;
  camera.height = height;
  camera.params = std::move(params);
  return camera;
}

// One moderately distorted camera per model (all 11 of COLMAP 3.8), as COLMAP would estimate
// for a 640x480 image.
inline std::vector<Camera> ModerateCameras() {
  using M = CameraModelId;
  return {
      MakeCamera(M::kSimplePinhole, {500, 320, 240}),
      MakeCamera(M::kPinhole, {500, 450, 320, 240}),
      MakeCamera(M::kSimpleRadial, {500, 320, 240, -0.1}),
      MakeCamera(M::kRadial, {500, 320, 240, -0.1, 0.02}),
      MakeCamera(M::kOpenCV, {500, 450, 320, 240, -0.2, 0.05, 0.001, -0.002}),
      MakeCamera(M::kOpenCVFisheye, {300, 310, 320, 240, 0.05, -0.01, 0.002, -0.0005}),
      MakeCamera(M::kFullOpenCV,
                 {500, 450, 320, 240, -0.2, 0.05, 0.001, -0.002, 0.01, 0.02, -0.01, 0.005}),
      MakeCamera(M::kFOV, {400, 410, 320, 240, 0.9}),
      MakeCamera(M::kSimpleRadialFisheye, {300, 320, 240, 0.05}),
      MakeCamera(M::kRadialFisheye, {300, 320, 240, 0.05, -0.01}),
      MakeCamera(M::kThinPrismFisheye,
                 {300, 310, 320, 240, 0.05, -0.01, 0.001, -0.002, 0.002, -0.0005, 0.0007, -0.0003}),
  };
}

}  // namespace vdtm::testing
