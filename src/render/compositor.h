// Per-pixel blending of the candidate photos (thesis §6.3-6.4; Buehler et al. 2001, §4): the
// inner loop of the renderer, over a G-buffer already rasterised.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "render/rasterizer.h"
#include "render/render_options.h"
#include "render/source_view.h"

namespace vdtm {

// A source photo as the inner loop reads it: its projection and depth-map constants in floats.
struct Candidate {
  const SourceView* view = nullptr;
  int32_t source = -1;  // index among the renderer's sources
  glm::vec4 rows[3];    // P = K [R | t] in the local frame; rows[2] gives the camera depth
  glm::vec3 center{0.0f};
  float width = 0.0f, height = 0.0f;
  // The depth level the visibility test reads (SourceView::DepthLevelFor(first_level)): face
  // ids, 16- or 32-bit, and the proxy's face planes that turn them into depths.
  const uint16_t* depth_face16 = nullptr;
  const int32_t* depth_face32 = nullptr;
  const glm::vec4* face_planes = nullptr;
  float depth_sx = 1.0f, depth_sy = 1.0f;  // prepared-image pixel -> depth-map pixel
  int depth_w = 0, depth_h = 0;
  float bias_per_depth = 0.0f;  // depth_bias_pixels / depth-map focal length
  float focal = 1.0f;           // the prepared image's focal length, pixels (geometric mean)
  int first_level = 0;          // the finest colour level the frame samples (SampleFiltered)
  // Exposure compensation (exposure.h): every sample's linear RGB is multiplied by this, the
  // inverse of the photo's estimated gain per channel; 1 leaves the photo as it is.
  glm::vec3 correction{1.0f};
  // The photo's presence in the frame's set (Renderer::Render, video/path_photo_sets.h): its
  // share of a blend slot and its weight are multiplied by this, so a photo entering or leaving
  // the set fades; 1 for every photo preselection keeps.
  float presence = 1.0f;
};

// The candidate for a frame that samples colour levels >= `first_level` of `view` and tests
// visibility at the matching depth level; those levels must be resident.
Candidate MakeCandidate(const SourceView& view, int32_t source, const RenderOptions& options,
                        int first_level = 0);

// The face id of the candidate's depth-map texel i (kNoFace where empty).
inline int32_t DepthFaceAt(const Candidate& c, size_t i) {
  if (c.depth_face16 != nullptr) {
    const uint16_t f = c.depth_face16[i];
    return f == kNoFace16 ? kNoFace : static_cast<int32_t>(f);
  }
  return c.depth_face32[i];
}
// A candidate with the geometry of `view` testing visibility at its coarsest depth level
// (always resident), sampling no colour: what preselection and level planning read.
Candidate MakeCoarseCandidate(const SourceView& view, int32_t source, const RenderOptions& options);
// The same candidate testing visibility at the coarsest depth level (always resident), for
// preselection; it samples no colour.
Candidate WithCoarsestDepth(const Candidate& c, const RenderOptions& options);

// The face the candidate's depth map holds at its pixel (u, v): the texel containing (u, v), no
// interpolation across silhouettes, so a far surface never borrows a near one's depth; kNoFace
// where the candidate sees nothing.
inline int32_t SeenFaceAt(const Candidate& c, float u, float v) {
  const int x = std::min(c.depth_w - 1, std::max(0, static_cast<int>(u * c.depth_sx)));
  const int y = std::min(c.depth_h - 1, std::max(0, static_cast<int>(v * c.depth_sy)));
  return DepthFaceAt(c, static_cast<size_t>(y) * c.depth_w + x);
}
// Does the local point p, at camera depth `z`, lie on the plane of the face `seen` (a real
// face, not kNoFace) along the candidate's ray to p, within the depth- and slope-scaled bias?
bool OnSeenFace(const Candidate& c, int32_t seen, const glm::vec3& p, float z,
                float tan_incidence);
// Is the local point p, at camera depth `z` and pixel (u, v) of the candidate, on the first
// surface the candidate sees there? Same face as the depth map's texel (SeenFaceAt), or on that
// face's plane (OnSeenFace); an empty texel sees nothing.
inline bool VisibleIn(const Candidate& c, const glm::vec3& p, float u, float v, float z,
                      int32_t face, float tan_incidence) {
  const int32_t seen = SeenFaceAt(c, u, v);
  if (seen == face) return true;
  if (seen == kNoFace) return false;
  return OnSeenFace(c, seen, p, z, tan_incidence);
}

// The candidate's frame as five half-spaces of the local frame (a . p + w >= 0): x >= 0,
// y >= 0, x <= W z, y <= H z, z >= 0, from the rows of P.
struct Frustum {
  glm::vec4 planes[5];
};
Frustum FrustumOf(const Candidate& c);
// False only when the whole box lies outside one half-space: then no point in it projects into
// the candidate's frame (an exact, conservative cull).
bool BoxMayBeInside(const Frustum& f, const glm::vec3& lo, const glm::vec3& hi);

// The foreshortening ratio in the footprint is capped: at grazing virtual rays it would pick
// needlessly blurry levels.
inline constexpr float kMaxFootprintCosRatio = 4.0f;

// Source pixels per output pixel, for the mip level: the surface patch one output pixel covers,
// `pixel_footprint` / |cos_v| (pixel_footprint = z_v / f_v), seen by the source at f_r |cos_r| / z_r.
inline float SourceFootprint(float pixel_footprint, float source_focal, float source_z,
                             float cos_r, float cos_v) {
  return pixel_footprint * source_focal / source_z * std::min(cos_r / cos_v, kMaxFootprintCosRatio);
}

// One pixel's blend in progress: the weighted sum of the samples' colours.
struct PixelBlend {
  glm::vec3 sum{0.0f};
  float total = 0.0f, top_weight = 0.0f;
  int32_t top = -1;
  uint8_t count = 0;

  // Adds a sample (RGB premultiplied by its feather `texel.w` > 0) with `weight` > 0, its colour
  // multiplied by `correction` (Candidate::correction). Every blend of photo colour goes through
  // here, so exposure compensation reaches every mode.
  void Add(const glm::vec4& texel, float weight, int32_t source, const glm::vec3& correction) {
    // The texel is premultiplied by its feather: divide it out for the colour.
    sum += (weight / texel.w) * correction * glm::vec3(texel);
    total += weight;
    if (count < 255) ++count;
    if (weight > top_weight) {
      top_weight = weight;
      top = source;
    }
  }
};

class InterpolatedWeights;

// Blends every covered pixel of `g` (rasterised from `mesh`) into `out` (colour, state, layers),
// 16x16 tiles in parallel; per tile only the candidates that may see it (frame and side culls,
// both exact) enter the per-pixel loop. `out`'s memory is reused.
// `face_rank` (kBestPerFace only): faces x candidates, the rank of each candidate for the face
// (0 = best); each pixel takes the best-ranked candidate that sees it.
// `interpolated` (kViewDependent with WeightMode other than kPixel): the per-face weights each
// pixel interpolates (vertex_weights.h); pixels they leave without weight are blended exactly.
void Composite(const std::vector<Candidate>& candidates, const LocalMesh& mesh,
               const GBuffer& g, const glm::vec3& virtual_center, float virtual_focal,
               const RenderOptions& options,
               const std::vector<int32_t>& face_rank, RenderResult* out,
               const InterpolatedWeights* interpolated = nullptr);

}  // namespace vdtm
