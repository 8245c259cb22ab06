// Support of a view: how much of a frame the photographs see well, measured before (or instead
// of) rendering it at full size, so a fly-around can say which of its frames leave the photos.
#pragma once

#include <string>
#include <vector>

#include "geometry/rigid3.h"
#include "render/renderer.h"

namespace vdtm {

struct SupportOptions {
  // A surface point is seen well when a photo that sees it (in frame, unmasked, visible) looks
  // at it from within this angle of the view's direction: half the largest azimuth gap an orbit
  // may cross (auto_path.h).
  double max_angle_deg = 30.0;
  // The frame is measured at this size of its longer side (pixels).
  int max_side = 160;
};

struct ViewSupport {
  double proxy_fraction = 0.0;  // of the frame's pixels, those the proxy covers
  double seen_fraction = 0.0;   // of the proxy's pixels, those a photo sees well (0 without any)
  // Of the frame's pixels, those a photo sees well.
  double SupportedFraction() const { return proxy_fraction * seen_fraction; }
};

// Renders the view small through `renderer` (its sources and options) and counts, among the
// proxy's pixels, those blended from photos (not hole-filled) whose most-weighted photo is within
// the angle.
ViewSupport MeasureViewSupport(const Renderer& renderer, const PinholeIntrinsics& intrinsics,
                               const Rigid3d& cam_from_world, const SupportOptions& options = {});

// Frames listed as ranges, "3-7, 12, 40-41", for messages.
std::string FrameRanges(const std::vector<int>& frames);

}  // namespace vdtm
