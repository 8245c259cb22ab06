#include "render/view_support.h"

#include <algorithm>
#include <cmath>

#include "core/numbers.h"

namespace vdtm {

ViewSupport MeasureViewSupport(const Renderer& renderer, const PinholeIntrinsics& intrinsics,
                               const Rigid3d& cam_from_world, const SupportOptions& options) {
  const double scale = std::min(
      1.0, static_cast<double>(options.max_side) / std::max(intrinsics.width, intrinsics.height));
  PinholeIntrinsics small = intrinsics;
  small.width = std::max(1, static_cast<int>(std::lround(intrinsics.width * scale)));
  small.height = std::max(1, static_cast<int>(std::lround(intrinsics.height * scale)));
  const double sx = static_cast<double>(small.width) / intrinsics.width;
  const double sy = static_cast<double>(small.height) / intrinsics.height;
  small.fx *= sx;
  small.cx *= sx;
  small.fy *= sy;
  small.cy *= sy;
  const RenderResult result = renderer.Render(small, cam_from_world);
  const ViewCamera view = ViewCamera::Make(small, cam_from_world, renderer.frame());
  const float min_cos = static_cast<float>(std::cos(options.max_angle_deg * kPi / 180.0));
  const auto& sources = renderer.sources();
  size_t proxy = 0, seen = 0;
  for (size_t i = 0; i < result.state.size(); ++i) {
    if (result.state[i] == PixelState::kEmpty) continue;
    ++proxy;
    const int32_t top = result.top_source[i];
    if (result.state[i] != PixelState::kColoured || top < 0) continue;
    // The G-buffer is the proxy at the output's pixel centres (also with supersampling).
    const glm::vec3 p = result.gbuffer.position[i];
    const glm::vec3 to_view = glm::normalize(view.center - p);
    const glm::vec3 to_photo = glm::normalize(sources[static_cast<size_t>(top)].camera.center - p);
    if (glm::dot(to_view, to_photo) >= min_cos) ++seen;
  }
  ViewSupport support;
  support.proxy_fraction = result.state.empty() ? 0.0 : static_cast<double>(proxy) / result.state.size();
  support.seen_fraction = proxy == 0 ? 0.0 : static_cast<double>(seen) / proxy;
  return support;
}

std::string FrameRanges(const std::vector<int>& frames) {
  std::string text;
  for (size_t i = 0; i < frames.size();) {
    size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    if (!text.empty()) text += ", ";
    text += std::to_string(frames[i]);
    if (j > i) text += "-" + std::to_string(frames[j]);
    i = j + 1;
  }
  return text;
}

}  // namespace vdtm
