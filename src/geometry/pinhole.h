// The ideal pinhole camera every rendered image is (prepared photos, depth maps, output frames;
// distorted photos are resampled first), and the pose of a camera looking at a point.
// Pixel convention (COLMAP): the upper-left pixel's centre is (0.5, 0.5).
#pragma once

#include <glm/glm.hpp>

#include "geometry/rigid3.h"

namespace vdtm {

struct Camera;

// Ideal pinhole intrinsics, pixels.
struct PinholeIntrinsics {
  double fx = 1.0;
  double fy = 1.0;
  double cx = 0.5;
  double cy = 0.5;
  int width = 1;
  int height = 1;

  // The same camera sampled at another resolution: pixel coordinates scale by new/old size.
  PinholeIntrinsics Resized(int new_width, int new_height) const;
  // Largest side at most `max_dimension` (never enlarged), aspect kept.
  PinholeIntrinsics FitWithin(int max_dimension) const;
};

// The ideal pinhole with the model's focal length(s), principal point and image size (for
// SIMPLE_PINHOLE and PINHOLE exactly the camera itself).
PinholeIntrinsics IdealPinholeOf(const Camera& camera);
// True for models without distortion (SIMPLE_PINHOLE, PINHOLE).
bool IsPinholeModel(const Camera& camera);

// cam_from_world of a camera at `center` looking at `target`, image y pointing as far as
// possible along -`up` (COLMAP: x right, y down, z forward). `up` must not be parallel to the
// viewing direction.
Rigid3d LookAt(const glm::dvec3& center, const glm::dvec3& target, const glm::dvec3& up);

}  // namespace vdtm
