#include "video/path_photo_sets.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/numbers.h"

namespace vdtm {

PathPhotoSets::PathPhotoSets(const Renderer& renderer, const CameraPath& path, int frames, int width,
                             int height, int window)
    : renderer_(renderer), path_(path), frames_(frames), width_(width), height_(height), window_(window) {
  VDTM_CHECK(frames >= 1 && window >= 0);
  const RenderOptions& options = renderer.options();
  const int cap = options.PreselectCap();
  keeps_all_ = options.blend != BlendMode::kViewDependent || cap <= 0 ||
               static_cast<size_t>(cap) >= renderer.sources().size();
}

const std::vector<int32_t>& PathPhotoSets::SetOf(int frame) {
  for (const auto& [key, set] : cache_) {
    if (key == frame) return set;
  }
  const PathPose pose = path_.Frame(frame, frames_);
  cache_.emplace_back(frame, renderer_.Preselect(FrameIntrinsics(pose, width_, height_), pose.cam_from_world));
  // A frame's window and the next frame's share all but one set.
  if (cache_.size() > static_cast<size_t>(2 * window_ + 2)) cache_.pop_front();
  return cache_.back().second;
}

std::vector<float> PathPhotoSets::Presence(int frame) {
  VDTM_CHECK(frame >= 0 && frame < frames_);
  if (keeps_all_) return {};
  std::vector<double> sum(renderer_.sources().size(), 0.0);
  double total = 0.0;
  for (int d = -window_; d <= window_; ++d) {
    int g = frame + d;
    if (path_.closed()) {
      g = ((g % frames_) + frames_) % frames_;
    } else if (g < 0 || g >= frames_) {
      continue;
    }
    // Raised cosine over the window: 1 at the frame, falling to 0 just beyond its ends.
    const double weight = 1.0 + std::cos(kPi * d / (window_ + 1));
    for (int32_t s : SetOf(g)) sum[s] += weight;
    total += weight;
  }
  std::vector<float> presence(sum.size());
  // Kept by every frame of the window: exactly 1 (no rounding), so the frame is preselection's.
  for (size_t s = 0; s < sum.size(); ++s) presence[s] = sum[s] >= total ? 1.0f : static_cast<float>(sum[s] / total);
  return presence;
}

}  // namespace vdtm
