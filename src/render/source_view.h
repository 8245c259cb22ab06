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

// Bilinear sample at continuous pixel coordinates (u, v) (pixel centres at +0.5), clamped to
// the image edge.
inline glm::vec4 SampleBilinear(const SourceView& view, float u, float v) {
  const int w = view.width(), h = view.height();
  const float x = u - 0.5f, y = v - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const float ax = x - fx0, ay = y - fy0;
  int x0 = static_cast<int>(fx0), y0 = static_cast<int>(fy0);
  int x1 = x0 + 1, y1 = y0 + 1;
  x0 = x0 < 0 ? 0 : (x0 >= w ? w - 1 : x0);
  x1 = x1 < 0 ? 0 : (x1 >= w ? w - 1 : x1);
  y0 = y0 < 0 ? 0 : (y0 >= h ? h - 1 : y0);
  y1 = y1 < 0 ? 0 : (y1 >= h ? h - 1 : y1);
  const glm::vec4* row0 = &view.texels[static_cast<size_t>(y0) * w];
  const glm::vec4* row1 = &view.texels[static_cast<size_t>(y1) * w];
  const glm::vec4 top = row0[x0] + ax * (row0[x1] - row0[x0]);
  const glm::vec4 bottom = row1[x0] + ax * (row1[x1] - row1[x0]);
  return top + ay * (bottom - top);
}

}  // namespace vdtm
