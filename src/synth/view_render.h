// Ground-truth rendering of one synthetic photograph: stratified supersampling with seeded jitter,
// TBB-parallel over rows and deterministic (each sample's jitter is a hash of seed, pixel and
// sample, never of scheduling), with the occluder's pixel coverage for masks.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "geometry/rigid3.h"
#include "synth/shading.h"

namespace vdtm {

// Viewing rays of a camera at the pixel corners (x, y) in {0..width} x {0..height} of COLMAP's
// continuous pixel coordinates, as points on the z = 1 plane of the camera frame. Rays inside a
// pixel are interpolated bilinearly: lens distortion is smooth at that scale, so the error is far
// below the sample spacing, and the iterative undistortion runs once per corner, not per sample.
struct SynthRayGrid {
  int width = 0;
  int height = 0;
  std::vector<glm::dvec3> corner_rays;  // (width + 1) * (height + 1), row-major

  glm::dvec3 At(double x, double y) const;
};

// A pinhole grid (fx, fy, cx, cy), for tests and as the distortion-free reference.
SynthRayGrid MakePinholeRayGrid(int width, int height, double fx, double fy, double cx, double cy);

struct SynthViewImages {
  FloatImage radiance;  // 3 channels, linear light
  FloatImage occluder;  // 1 channel: fraction of the pixel's samples that hit the occluder
};

// Renders the view with samples_per_axis^2 stratified samples per pixel.
SynthViewImages RenderSynthView(const SynthShader& shader, const SynthRayGrid& rays,
                                const Rigid3d& cam_from_world, int samples_per_axis,
                                uint64_t seed);

}  // namespace vdtm
