// Temporal coherence along a camera path. Preselection (render/preselect.h) keeps each frame's
// best photos up to a cap, and the set it keeps can change from one frame to the next: every
// pixel that blended a photo it drops changes at once, a pop in the video. Instead, each photo's
// presence in a frame (Renderer::Render's `presence`, which scales its blend slot and weight) is
// the share of the frames around it, within `window` frames each side and weighted by a raised
// cosine, whose preselection keeps it: a photo entering or leaving the set fades in or out over
// the 2 window + 1 frames, eased at both ends (ULR's threshold responds most to the first and
// last bit of a photo's slot). Where the sets around a frame agree, the frame is exactly the one
// preselection alone renders. A frame depends only on the path and its index, not on the frames
// rendered before it, so shards and resumed renders agree; a closed path's window wraps.
#pragma once

#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

#include "path/camera_path.h"
#include "render/renderer.h"

namespace vdtm {

// The default window, frames each side: a photo enters or leaves over 9 frames, 0.3 s of a
// 30 fps video.
inline constexpr int kDefaultPhotoSetWindow = 4;

class PathPhotoSets {
 public:
  // Frames of `width` x `height` along `path` of `frames` frames, rendered by `renderer` (which
  // must outlive this); `window` >= 0 frames each side (0: each frame its own set).
  PathPhotoSets(const Renderer& renderer, const CameraPath& path, int frames, int width, int height,
                int window);

  // The presence of every source in frame `frame` (Renderer::Render's `presence`), or empty when
  // preselection keeps every photo anyway (no set changes along the path).
  std::vector<float> Presence(int frame);

 private:
  const std::vector<int32_t>& SetOf(int frame);

  const Renderer& renderer_;
  const CameraPath& path_;
  int frames_, width_, height_, window_;
  bool keeps_all_ = false;
  std::deque<std::pair<int, std::vector<int32_t>>> cache_;  // the sets of the last frames asked
};

}  // namespace vdtm
