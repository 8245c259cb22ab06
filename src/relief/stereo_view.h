// The photographs as model-based stereo reads them (thesis ch. 7): per photo, a grey pyramid of
// its ideal pinhole image (distorted photos resampled through the camera model, as the renderer's
// sources are; render/source_view.h), which pixels may be matched (masks, pure blue, the frame),
// and the proxy's depth seen from that camera at every level: the depth each pixel's search is
// centred on, and the "shadow map" that says whether a neighbour sees a point at all.
//
// Only the levels the search reads are kept: the finest (no side longer than
// ReliefOptions::stereo_size) and the coarser ones above it, about 6 bytes per pixel of the
// finest level in all.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "importers/project.h"
#include "render/rasterizer.h"
#include "render/view_geometry.h"

namespace vdtm {

struct StereoLevel {
  ViewCamera camera;     // this level's ideal pinhole, local frame
  cv::Mat grey;          // CV_32F, sRGB-encoded luminance in [0, 1]
  cv::Mat valid;         // CV_8U, 1 = may be matched (inside the frame, not masked)
  cv::Mat proxy_depth;   // CV_32F, camera depth z of the proxy; +inf where it shows none
};

struct StereoView {
  const Image* image = nullptr;
  std::vector<StereoLevel> levels;  // levels[0] the finest searched, then coarser by halves
};

// The pyramid level (of halvings of the photo) whose larger side is at most `max_size`.
int FinestStereoLevel(int width, int height, int max_size);

// Loads every registered photo of `project` (in parallel, all decoded at once, then each
// dropped once its pyramid is made) and keeps `levels` levels from the one of FinestStereoLevel. Throws InputError for a missing or unreadable photo or mask, or one whose
// size differs from its camera's.
std::vector<StereoView> LoadStereoViews(const Project& project, const LocalMesh& mesh,
                                        const LocalFrame& frame, int max_size, int levels);

// Bytes LoadStereoViews needs for `project`'s photos at most (from the cameras' sizes alone):
// the pyramids it keeps, one decoded photo per thread while loading, and the depth maps the
// searches leave at the finest level.
size_t StereoViewBytes(const Project& project, int max_size, int levels);

// Nearest-texel lookup of a CV_32F map at continuous pixel coordinates (centre at +0.5); false
// outside the map.
inline bool LookupNearest(const cv::Mat& map, float u, float v, float* value) {
  const int x = static_cast<int>(u), y = static_cast<int>(v);
  if (!(u >= 0.0f) || !(v >= 0.0f) || x >= map.cols || y >= map.rows) return false;
  *value = map.at<float>(y, x);
  return true;
}

}  // namespace vdtm
