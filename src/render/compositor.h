// Per-pixel blending of the candidate photos (thesis §6.3-6.4; Buehler et al. 2001, §4): the
// inner loop of the renderer, over a G-buffer already rasterised.
#pragma once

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
  float depth_sx = 1.0f, depth_sy = 1.0f;  // prepared-image pixel -> depth-map pixel
  int depth_w = 0, depth_h = 0;
  float bias_per_depth = 0.0f;  // depth_bias_pixels / depth-map focal length
  float focal = 1.0f;           // the prepared image's focal length, pixels (geometric mean)
};

Candidate MakeCandidate(const SourceView& view, int32_t source, const RenderOptions& options);

// Is the local point, at camera depth `z` and pixel (u, v) of the candidate, on the first
// surface the candidate sees there? Same face as the depth map's texel, or a depth within the
// depth- and slope-scaled bias. The texel is the one containing (u, v): no interpolation across
// silhouettes, so a far surface never borrows a near one's depth.
bool VisibleIn(const Candidate& c, float u, float v, float z, int32_t face, float tan_incidence);

// Blends every covered pixel of `g` (rasterised from `mesh`) into `out` (colour, state, layers),
// 16x16 tiles in parallel; per tile only the candidates that may see it (frame and side culls,
// both exact) enter the per-pixel loop. `out`'s memory is reused.
// `face_rank` (kBestPerFace only): faces x candidates, the rank of each candidate for the face
// (0 = best); each pixel takes the best-ranked candidate that sees it.
void Composite(const std::vector<Candidate>& candidates, const LocalMesh& mesh,
               const GBuffer& g, const glm::vec3& virtual_center, float virtual_focal,
               const RenderOptions& options,
               const std::vector<int32_t>& face_rank, RenderResult* out);

}  // namespace vdtm
