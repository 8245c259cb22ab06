// Every camera model of COLMAP 3.8 with its exact maths (COLMAP src/base/camera_models.h).
// Parameter layouts (same order as COLMAP):
//   0 SIMPLE_PINHOLE         f, cx, cy
//   1 PINHOLE                fx, fy, cx, cy
//   2 SIMPLE_RADIAL          f, cx, cy, k
//   3 RADIAL                 f, cx, cy, k1, k2
//   4 OPENCV                 fx, fy, cx, cy, k1, k2, p1, p2
//   5 OPENCV_FISHEYE         fx, fy, cx, cy, k1, k2, k3, k4
//   6 FULL_OPENCV            fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6
//   7 FOV                    fx, fy, cx, cy, omega
//   8 SIMPLE_RADIAL_FISHEYE  f, cx, cy, k
//   9 RADIAL_FISHEYE         f, cx, cy, k1, k2
//  10 THIN_PRISM_FISHEYE     fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1
// Pixel convention: the upper-left pixel's centre is (0.5, 0.5).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vdtm {

enum class CameraModelId : int {
  kSimplePinhole = 0,
  kPinhole = 1,
  kSimpleRadial = 2,
  kRadial = 3,
  kOpenCV = 4,
  kOpenCVFisheye = 5,
  kFullOpenCV = 6,
  kFOV = 7,
  kSimpleRadialFisheye = 8,
  kRadialFisheye = 9,
  kThinPrismFisheye = 10,
};

struct CameraModelInfo {
  CameraModelId id;
  std::string_view name;         // COLMAP's spelling, e.g. "SIMPLE_RADIAL"
  int num_params;
  std::string_view params_info;  // e.g. "f, cx, cy, k"
  std::vector<int> focal_idxs;   // indices of f or fx, fy
  std::vector<int> pp_idxs;      // indices of cx, cy
  std::vector<int> extra_idxs;   // distortion parameters
};

// nullptr for ids/names that COLMAP 3.8 does not define (newer models, garbage).
const CameraModelInfo* FindCameraModel(int model_id);
const CameraModelInfo* FindCameraModel(std::string_view name);
const CameraModelInfo& GetCameraModel(CameraModelId id);
const std::vector<CameraModelInfo>& AllCameraModels();

}  // namespace vdtm

#include "geometry/camera_models_impl.h"  // templated projection, usable with ceres::Jet
