// Preparing one source photograph for rendering, once (thesis §6.3.1, §6.5.1-6.5.2):
//   1. an ideal pinhole image in linear light: a photo from a distorted camera model is resampled
//      through the model's exact projection (Camera::ImageFromCam per pinhole pixel, cv::remap);
//   2. a feather weight: 0 outside the frame, on masked pixels (mask files, pure blue) and on the
//      proxy's silhouettes and depth jumps in this photo, rising smoothly to 1 over a distance
//      given as a fraction of the image diagonal (scale-free), from the distance transform;
//   3. the proxy's depth map seen from this camera (the "shadow map") with face ids, for the
//      visibility test.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "render/rasterizer.h"
#include "render/texels.h"
#include "render/undistortion_map.h"
#include "render/view_geometry.h"

namespace vdtm {

struct SourceViewOptions {
  // The feather ramp's length as a fraction of the photo's diagonal.
  double feather_fraction = 0.03;
  // Also feather away from the proxy's silhouettes and depth discontinuities in the photo, where
  // a rough proxy and the real edge disagree (thesis §6.5.2's treatment of occlusion edges).
  bool feather_silhouettes = true;
  // Depth-map resolution relative to the prepared photo, in (0, 1]. At 0.5 a photo's own
  // silhouette pixels test against a neighbour's face and rendering at a source camera drops
  // from 59 to 40 dB (renderer_test), so full resolution is the default: the maps hold 2-byte
  // face ids, not depths (DepthLevel).
  double depth_map_scale = 1.0;
  // Build a mip pyramid so that minified photos are sampled without aliasing.
  bool mipmaps = true;
  // Colour storage: kAuto keeps 8-bit sRGB for 8-bit photos and half floats (TexelFormat::kHalf)
  // for photos of more bits (16-bit files, EXR: the project's reader decides, see
  // render_io/project_render.h); k8 always 8 bits (half the memory, low bits rounded away);
  // k16 always half floats, also for linear float photos given in memory.
  enum class Precision : uint8_t { kAuto = 0, k8 = 8, k16 = 16 };
  Precision precision = Precision::kAuto;

  bool Validate(std::string* why) const;
};

// A read-only mapping of part of a prepared-source file (source_cache.h); unmapped when the last
// level reading it is released.
struct FileMapping {
  void* base = nullptr;
  size_t length = 0;
  FileMapping() = default;
  FileMapping(const FileMapping&) = delete;
  FileMapping& operator=(const FileMapping&) = delete;
  ~FileMapping();
};

inline constexpr uint16_t kNoFace16 = 0xFFFF;

// One level of a source's depth map ("shadow map"), stored as the id of the nearest proxy face
// per texel: with the face's plane (LocalMesh::face_planes) a ray gives that surface's depth
// exactly, so the map is lossless in 2 bytes per texel (4 for meshes of 65535 faces or more).
struct DepthLevel {
  int width = 0, height = 0;
  std::vector<uint16_t> face16;  // kNoFace16 where empty; used when the mesh is small
  std::vector<int32_t> face32;   // kNoFace where empty; used otherwise
  const uint16_t* mapped16 = nullptr;  // the same mapped from the cache
  const int32_t* mapped32 = nullptr;

  const uint16_t* data16() const { return mapped16 != nullptr ? mapped16 : (face16.empty() ? nullptr : face16.data()); }
  const int32_t* data32() const { return mapped32 != nullptr ? mapped32 : (face32.empty() ? nullptr : face32.data()); }
  bool resident() const { return data16() != nullptr || data32() != nullptr; }
  void Release() {
    std::vector<uint16_t>().swap(face16);
    std::vector<int32_t>().swap(face32);
    mapped16 = nullptr;
    mapped32 = nullptr;
  }
};
// Whether face ids of a mesh with `faces` faces fit the 16-bit maps.
inline bool UsesShortFaceIds(size_t faces) { return faces < kNoFace16; }

// A prepared source, compact (issue 13: ~8 bytes per photo pixel with every level resident,
// ~13 for photos of more than 8 bits):
//   colour   level 0 is the prepared pinhole photo in 8-bit sRGB (or half floats: texels.h),
//            feather in alpha; level l + 1
//            is the premultiplied 2x2 mean of level l (sizes round up, the last row/column
//            repeated), down to 1x1 (a single level without mip-maps);
//   depth    face ids (DepthLevel), level 0 at depth_map_scale of the photo, level l + 1
//            point-sampled from level l,
//            down to the first level no side of which exceeds kPreselectDepthSize. Depth level
//            l serves the visibility test of a frame that samples colour levels >= l.
// Levels below `first_resident` are not in memory (SourceStore loads them for the frames that
// need them); every field above them is.
struct SourceView {
  std::string name;
  ViewCamera camera;  // the prepared image's ideal pinhole, local frame
  std::vector<TexelLevel> color;
  std::vector<DepthLevel> depth;
  int first_resident = 0;
  std::shared_ptr<const std::vector<glm::vec4>> face_planes;  // the proxy's, LocalMesh
  bool short_face_ids = true;  // DepthLevel::face16 (else face32)
  std::vector<std::shared_ptr<const FileMapping>> mappings;  // of the mapped levels

  int width() const { return camera.intrinsics.width; }
  int height() const { return camera.intrinsics.height; }
  int color_levels() const { return static_cast<int>(color.size()); }
  int depth_levels() const { return static_cast<int>(depth.size()); }
  // The depth level for a frame whose finest colour level is `level`.
  int DepthLevelFor(int level) const { return std::min(level, depth_levels() - 1); }
  // Bytes of the levels >= `level` (colour and depth): what a frame at that level keeps resident.
  size_t BytesFrom(int level) const;
};

// Bytes per photo pixel of a prepared source with every level resident, on a mesh of `faces`
// faces: 4 of colour (8 for kHalf) and 2 (or 4) of face ids per texel, each with its pyramid
// (x 4/3).
inline double SourceBytesPerPixel(size_t faces, TexelFormat format = TexelFormat::kSrgb8) {
  return (static_cast<double>(TexelBytes(format)) + (UsesShortFaceIds(faces) ? 2.0 : 4.0)) * 4.0 / 3.0;
}

// The depth level preselection tests against, the coarsest, always resident: no side longer
// than this many pixels (about 0.2 MB per photo).
inline constexpr int kPreselectDepthSize = 256;

// `photo_linear` is RGB (or more channels; the first three are used) at the camera's size;
// `validity` is 1 channel (1 usable, 0 masked) or null for all-valid. `undistortion` must be
// given for a camera with distortion (UndistortionMap::Make(camera)), and may be null otherwise.
SourceView PrepareSourceView(const std::string& name, const Camera& camera,
                             const Rigid3d& cam_from_world, const FloatImage& photo_linear,
                             const FloatImage* validity, const UndistortionMap* undistortion,
                             const LocalMesh& mesh, const LocalFrame& frame,
                             const SourceViewOptions& options);

// A photo as a project's photos are decoded (ReadImageSrgb8): 8-bit sRGB RGB at the camera's
// size, 3 bytes per pixel instead of 12 as floats; `validity` 1 byte per pixel (1 = usable) or
// empty for all-valid. The colour of a pinhole photo is stored as decoded, so rendering at a
// source camera gives back the file's values.
SourceView PrepareSourceView(const std::string& name, const Camera& camera,
                             const Rigid3d& cam_from_world, const Image8& photo,
                             const std::vector<uint8_t>& validity,
                             const UndistortionMap* undistortion, const LocalMesh& mesh,
                             const LocalFrame& frame, const SourceViewOptions& options);

// A photo of more than 8 bits (ReadImageHalfLinear): linear RGB half floats at the camera's
// size; stored as TexelFormat::kHalf, so rendering at a source camera gives back its values
// within half-float precision (values above 1 included).
SourceView PrepareSourceView(const std::string& name, const Camera& camera,
                             const Rigid3d& cam_from_world, const HalfImage& photo,
                             const std::vector<uint8_t>& validity,
                             const UndistortionMap* undistortion, const LocalMesh& mesh,
                             const LocalFrame& frame, const SourceViewOptions& options);

inline glm::vec4 SampleBilinear(const SourceView& view, float u, float v) {
  return SampleLevel(view.color[0], u, v);
}

// 2^-level, colour level `level`'s pixels per level-0 pixel (level < 127): built from its
// exponent bits, exact.
inline float LevelScale(int level) {
  const uint32_t bits = static_cast<uint32_t>(127 - level) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  return scale;
}

// SampleFiltered reads level `first_level` alone at every footprint below this, whatever the
// pyramid: sqrt(2) 2^first_level, less a relative margin of 1e-3 that covers log2's rounding
// and that of a caller's bound on the footprint (the compositor's, which skips computing it).
inline float SingleLevelFootprint(int first_level) {
  return 0.999f * 1.41421356f * static_cast<float>(1 << first_level);
}
// SampleFiltered's sample where it reads level `first_level` alone.
inline glm::vec4 SampleSingleLevel(const SourceView& view, int first_level, float u, float v,
                                   const float* lut) {
  const float s = LevelScale(first_level);
  return SampleLevel(view.color[first_level], u * s, v * s, lut);
}

// Trilinear sample for a footprint of `footprint` source pixels per output pixel: level
// log2(footprint) - 0.5 of the pyramid (a half-level bias towards sharpness: bilinear taps
// already average over about a pixel), blended between the two nearest levels; plain bilinear
// on the full-resolution image below footprint sqrt(2) (so a coincident view samples exactly).
// Levels finer than `first_level` are not used: the frame sampling at that level or coarser
// (Renderer picks it per frame and photo, so the result does not depend on what is resident).
inline glm::vec4 SampleFiltered(const SourceView& view, int first_level, float u, float v,
                                float footprint, const float* lut = SrgbDecodeTable()) {
  constexpr float kSqrt2 = 1.41421356f;
  const int last = view.color_levels() - 1;
  float level = 0.0f;
  if (footprint > kSqrt2 && last > 0) {
    level = std::min(std::log2(footprint) - 0.5f, static_cast<float>(last));
  }
  if (level < static_cast<float>(first_level)) level = static_cast<float>(first_level);
  const int l0 = static_cast<int>(level);
  const float t = level - static_cast<float>(l0);
  // Written out rather than as a helper lambda, which compilers leave as a call. Level l's
  // scale 2^-l is exact in a float: a multiplication, not the division it would take.
  const float s0 = LevelScale(l0);
  const glm::vec4 a = SampleLevel(view.color[l0], u * s0, v * s0, lut);
  if (t <= 0.0f || l0 >= last) return a;
  const float s1 = 0.5f * s0;
  return a + t * (SampleLevel(view.color[l0 + 1], u * s1, v * s1, lut) - a);
}

}  // namespace vdtm
