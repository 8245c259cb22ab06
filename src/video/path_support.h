// Whether a camera path stays where the photographs can show the scene: each frame's support
// (render/view_support.h), judged against how much of their own frames the photos' views of the
// proxy fill. The fly-around's warning (video/flyaround.h); path itself renders nothing.
#pragma once

#include <vector>

#include "path/camera_path.h"
#include "render/renderer.h"
#include "render/view_support.h"
#include "scene/reconstruction.h"

namespace vdtm {

struct PathSupportOptions {
  SupportOptions support;
  // A frame leaves the photos' support when a photo sees well less than this fraction of the
  // proxy it shows (it looks where no photo looked: behind a façade, from far off their side) ...
  double min_seen_fraction = 0.5;
  // ... or when the proxy fills less than this fraction of what it fills of the median photo's
  // frame (it looks away from the subject, or the subject is a speck).
  double min_proxy_ratio = 0.25;
};

struct PathSupport {
  std::vector<int> unsupported;        // frames that leave the photos' support, increasing
  double reference_proxy_fraction = 0.0;  // the median photo's frame fraction the proxy covers
  double worst_seen_fraction = 1.0;    // over the frames measured
  double median_seen_fraction = 1.0;
};

// Measures `frames` (indices into a path of `frame_count` frames) at `width` x `height`.
PathSupport MeasurePathSupport(const Renderer& renderer, const Reconstruction& model,
                               const CameraPath& path, int frame_count, const std::vector<int>& frames,
                               int width, int height, const PathSupportOptions& options = {});

}  // namespace vdtm
