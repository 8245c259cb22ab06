// A source photo as the renderer's inner loops read it (Candidate): its projection, its depth
// map's visibility test and its frustum, in floats, in the local frame.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <glm/glm.hpp>

#include "render/render_options.h"
#include "render/source_view.h"

namespace vdtm {

// tan(incidence) is clamped: beyond ~87 degrees the visibility bias would swallow any occluder.
inline constexpr float kMaxTanIncidence = 20.0f;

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
inline bool OnSeenFace(const Candidate& c, int32_t seen, const glm::vec3& p, float z,
                       float tan_incidence) {
  // The ray c + t (p - c) meets the seen face's plane n . q = w at t = (w - n . c) / n . (p - c),
  // at camera depth t z.
  const glm::vec4 plane = c.face_planes[seen];
  const glm::vec3 n(plane);
  const float denominator = glm::dot(n, p - c.center);
  if (denominator == 0.0f) return false;
  const float seen_z = z * (plane.w - glm::dot(n, c.center)) / denominator;
  const float tolerance =
      z * c.bias_per_depth * (1.0f + std::min(tan_incidence, kMaxTanIncidence));
  return std::abs(seen_z - z) <= tolerance;
}
// tan(incidence) of the ray d from the candidate to a surface of unit normal n: from n . d and
// d2 = |d|^2.
inline float TanIncidence(float n_dot_d, float d2) {
  return std::sqrt(std::max(0.0f, d2 - n_dot_d * n_dot_d)) / std::abs(n_dot_d);
}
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
// VisibleIn for the ray d = p - c (n . d and |d|^2), its slope term computed only off the depth
// map's face, where the plane test needs it (the per-pixel loops' form).
inline bool VisibleAlong(const Candidate& c, const glm::vec3& p, float u, float v, float z,
                         int32_t face, float n_dot_d, float d2) {
  const int32_t seen = SeenFaceAt(c, u, v);
  if (seen == face) return true;
  if (seen == kNoFace) return false;
  return OnSeenFace(c, seen, p, z, TanIncidence(n_dot_d, d2));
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

}  // namespace vdtm
