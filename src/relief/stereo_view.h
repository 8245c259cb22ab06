// The photographs as model-based stereo reads them (thesis ch. 7): per photo, a grey pyramid of
// its ideal pinhole image (distorted photos resampled through the camera model, as the renderer's
// sources are; render/source_view.h), which pixels may be matched (masks, pure blue, the frame),
// and the proxy's depth seen from that camera at every level: the depth each pixel's search is
// centred on, and the "shadow map" that says whether a neighbour sees a point at all.
//
// Only the levels the search reads are kept: the finest (no side longer than
// ReliefOptions::stereo_size) and the coarser ones above it, about 11 bytes per pixel of the
// finest level in all. A shell (StereoShell) is what is known of a photo before it is decoded.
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

// What planning the search needs of a photo, without decoding it (MakeStereoShells): the
// cameras of the levels LoadStereoView keeps, and the middle of the surface it sees.
struct StereoShell {
  const Image* image = nullptr;
  std::vector<ViewCamera> cameras;  // per level as StereoView::levels (finest first)
  size_t photo_pixels = 0;          // of the ideal pinhole image at full size
  bool has_middle = false;          // false when the proxy shows nothing to the photo
  glm::vec3 middle{0.0f};           // local frame: the median proxy depth at the coarsest level,
                                    // on the optical axis

  // Bytes of the pyramid LoadStereoView keeps: grey (4) + validity (1) + proxy depth (4) per
  // texel of each level.
  size_t PyramidBytes() const;
  // Bytes while it loads: decoded (3 + 1 bytes per pixel), its full-size grey and validity and
  // the resampling's scratch, 12 bytes per pixel together.
  size_t DecodeBytes() const { return 12 * photo_pixels; }
};

// The pyramid level (of halvings of the photo) whose larger side is at most `max_size`.
int FinestStereoLevel(int width, int height, int max_size);

// Every registered photo's shell, from the cameras and the proxy alone (its coarsest level's
// proxy depth is rasterised for the middle, then dropped), in parallel.
std::vector<StereoShell> MakeStereoShells(const Project& project, const LocalMesh& mesh, const LocalFrame& frame,
                                          int max_size, int levels);

// Loads photos `photos` (indices into project.model.images) and keeps `levels` levels from the
// one of FinestStereoLevel, at most `concurrency` photos decoded at once (each dropped once its
// pyramid is made). Throws InputError for a missing or unreadable photo or mask, or one whose
// size differs from its camera's (the first such photo's error).
std::vector<StereoView> LoadStereoViews(const Project& project, const std::vector<int>& photos,
                                        const LocalMesh& mesh, const LocalFrame& frame, int max_size, int levels,
                                        int concurrency);

// Bytes of a loaded pyramid (what StereoShell::PyramidBytes predicts).
size_t StereoViewBytes(const StereoView& view);

// Nearest-texel lookup of a CV_32F map at continuous pixel coordinates (centre at +0.5); false
// outside the map.
inline bool LookupNearest(const cv::Mat& map, float u, float v, float* value) {
  const int x = static_cast<int>(u), y = static_cast<int>(v);
  if (!(u >= 0.0f) || !(v >= 0.0f) || x >= map.cols || y >= map.rows) return false;
  *value = map.at<float>(y, x);
  return true;
}

}  // namespace vdtm
