// Preparing one source photograph for rendering, once (thesis §6.3.1, §6.5.1-6.5.2):
//   1. an ideal pinhole image in linear light: a photo from a distorted camera model is resampled
//      through the model's exact projection (Camera::ImageFromCam per pinhole pixel, cv::remap);
//   2. a feather weight: 0 outside the frame, on masked pixels (mask files, pure blue) and on the
//      proxy's silhouettes and depth jumps in this photo, rising smoothly to 1 over a distance
//      given as a fraction of the image diagonal (scale-free), from the distance transform;
//   3. the proxy's depth map seen from this camera (the "shadow map") with face ids, for the
//      visibility test.
#pragma once

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "render/rasterizer.h"
#include "render/view_geometry.h"

namespace vdtm {

struct SourceViewOptions {
  // The feather ramp's length as a fraction of the photo's diagonal.
  double feather_fraction = 0.03;
  // Also feather away from the proxy's silhouettes and depth discontinuities in the photo, where
  // a rough proxy and the real edge disagree (thesis §6.5.2's treatment of occlusion edges).
  bool feather_silhouettes = true;
  // Depth-map resolution relative to the prepared photo, in (0, 1].
  double depth_map_scale = 1.0;
  // Build a mip pyramid so that minified photos are sampled without aliasing.
  bool mipmaps = true;

  bool Validate(std::string* why) const;
};

// Resampling maps from an ideal pinhole image to a distorted photo (cv::remap convention: pixel
// centres at integer coordinates), shared by all photos of one camera.
struct UndistortionMap {
  PinholeIntrinsics pinhole;
  std::vector<float> map_x;  // source x per pinhole pixel, -1 where the model cannot project
  std::vector<float> map_y;

  static UndistortionMap Make(const Camera& camera);
};

struct SourceView {
  std::string name;
  ViewCamera camera;              // the prepared image's ideal pinhole, local frame
  // Linear RGB premultiplied by the feather weight, and the feather weight in [0, 1]; row-major.
  std::vector<glm::vec4> texels;
  // Coarser levels for minified sampling (level l + 1 is the 2x2 mean of level l; sizes round
  // up, the last row/column repeated); pyramid[0] is level 1. Empty when not built.
  struct Level {
    int width = 0, height = 0;
    std::vector<glm::vec4> texels;
  };
  std::vector<Level> pyramid;
  ViewCamera depth_camera;        // the depth map's camera (same pose, scaled intrinsics)
  std::vector<float> depth;       // camera z of the nearest proxy surface, +inf where empty
  std::vector<int32_t> depth_face;

  int width() const { return camera.intrinsics.width; }
  int height() const { return camera.intrinsics.height; }
};

// `photo_linear` is RGB (or more channels; the first three are used) at the camera's size;
// `validity` is 1 channel (1 usable, 0 masked) or null for all-valid. `undistortion` must be
// given for a camera with distortion (UndistortionMap::Make(camera)), and may be null otherwise.
SourceView PrepareSourceView(const std::string& name, const Camera& camera,
                             const Rigid3d& cam_from_world, const FloatImage& photo_linear,
                             const FloatImage* validity, const UndistortionMap* undistortion,
                             const LocalMesh& mesh, const LocalFrame& frame,
                             const SourceViewOptions& options);

// Bilinear sample of a texel grid at continuous pixel coordinates (u, v) (pixel centres at
// +0.5), clamped to the edge.
inline glm::vec4 SampleGrid(const glm::vec4* texels, int w, int h, float u, float v) {
  const float x = u - 0.5f, y = v - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const float ax = x - fx0, ay = y - fy0;
  int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0);
  int x1 = x0 + 1, y1 = y0 + 1;
  x0 = x0 < 0 ? 0 : (x0 >= w ? w - 1 : x0);
  x1 = x1 < 0 ? 0 : (x1 >= w ? w - 1 : x1);
  y0 = y0 < 0 ? 0 : (y0 >= h ? h - 1 : y0);
  y1 = y1 < 0 ? 0 : (y1 >= h ? h - 1 : y1);
  const glm::vec4* row0 = &texels[static_cast<size_t>(y0) * w];
  const glm::vec4* row1 = &texels[static_cast<size_t>(y1) * w];
  const glm::vec4 top = row0[x0] + ax * (row0[x1] - row0[x0]);
  const glm::vec4 bottom = row1[x0] + ax * (row1[x1] - row1[x0]);
  return top + ay * (bottom - top);
}

inline glm::vec4 SampleBilinear(const SourceView& view, float u, float v) {
  return SampleGrid(view.texels.data(), view.width(), view.height(), u, v);
}

// Trilinear sample for a footprint of `footprint` source pixels per output pixel: level
// log2(footprint) - 0.5 of the pyramid (a half-level bias towards sharpness: bilinear taps
// already average over about a pixel), blended between the two nearest levels; plain bilinear
// on the full-resolution image below footprint sqrt(2) (so a coincident view samples exactly).
inline glm::vec4 SampleFiltered(const SourceView& view, float u, float v, float footprint) {
  constexpr float kSqrt2 = 1.41421356f;
  if (!(footprint > kSqrt2) || view.pyramid.empty()) return SampleBilinear(view, u, v);
  const float level =
      std::min(std::log2(footprint) - 0.5f, static_cast<float>(view.pyramid.size()));
  const int l0 = static_cast<int>(level);
  const float t = level - l0;
  const auto at = [&](int l) {
    if (l == 0) return SampleBilinear(view, u, v);
    const SourceView::Level& p = view.pyramid[l - 1];
    const float s = 1.0f / static_cast<float>(1 << l);
    return SampleGrid(p.texels.data(), p.width, p.height, u * s, v * s);
  };
  const glm::vec4 a = at(l0);
  if (t <= 0.0f || l0 >= static_cast<int>(view.pyramid.size())) return a;
  return a + t * (at(l0 + 1) - a);
}

}  // namespace vdtm
