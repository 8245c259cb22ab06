// The resampling map from a distorted camera's photo to its ideal pinhole image, which sources
// are prepared on (source_view.h).
#pragma once

#include <vector>

#include "geometry/camera.h"
#include "geometry/pinhole.h"

namespace vdtm {

// Resampling maps from an ideal pinhole image to a distorted photo (cv::remap convention: pixel
// centres at integer coordinates), shared by all photos of one camera.
struct UndistortionMap {
  PinholeIntrinsics pinhole;
  std::vector<float> map_x;  // source x per pinhole pixel, below -1 where there is none (the model
                             // cannot project the ray, or it would be a ghost)
  std::vector<float> map_y;

  // Which pixels the map checks against the model's inverse, to drop ghosts past a fold of the
  // distortion: every pixel, or every pixel only where the map may fold (a cell turning over, the
  // edge of the model's domain, or a lattice pixel failing the check), which gives the same map
  // without a Newton solve per pixel for the usual lens (1 MP SIMPLE_RADIAL: 112 -> 24 ms,
  // `render_bench --benchmark_filter=UndistortionMap`).
  enum class InverseCheck { kEveryPixel, kWhereMapMayFold };
  static UndistortionMap Make(const Camera& camera,
                              InverseCheck check = InverseCheck::kWhereMapMayFold);
};

}  // namespace vdtm
