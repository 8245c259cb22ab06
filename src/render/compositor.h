// Per-pixel blending of the candidate photos (thesis §6.3-6.4; Buehler et al. 2001, §4): the
// inner loop of the renderer, over a G-buffer already rasterised.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "render/candidate.h"
#include "render/rasterizer.h"
#include "render/render_options.h"

namespace vdtm {

// The foreshortening ratio in the footprint is capped: at grazing virtual rays it would pick
// needlessly blurry levels.
inline constexpr float kMaxFootprintCosRatio = 4.0f;

// Source pixels per output pixel, for the mip level: the surface patch one output pixel covers,
// `pixel_footprint` / |cos_v| (pixel_footprint = z_v / f_v), seen by the source at f_r |cos_r| / z_r.
inline float SourceFootprint(float pixel_footprint, float source_focal, float source_z,
                             float cos_r, float cos_v) {
  return pixel_footprint * source_focal / source_z * std::min(cos_r / cos_v, kMaxFootprintCosRatio);
}

// SourceFootprint's cos ratio at cos_r = 1, its largest: one output pixel's bound for all its
// samples (SampleForFootprint).
inline float CosRatioBound(float cos_v) { return std::min(1.0f / cos_v, kMaxFootprintCosRatio); }

// The sample of candidate `c` at its pixel (u, v), camera depth z, for an output pixel of
// `pixel_footprint` (z_v / f_v) seeing the surface at cos_v, the source at cos_r =
// |n_dot_d| / sqrt(d2): SampleFiltered at SourceFootprint. `cos_ratio_bound` is
// CosRatioBound(cos_v): where the footprint's bound with it is below SingleLevelFootprint, the
// sample reads the frame's first level whatever the footprint, which is then not computed (no
// square root, no division).
inline glm::vec4 SampleForFootprint(const Candidate& c, float u, float v, float z, float n_dot_d,
                                    float d2, float pixel_footprint, float cos_v,
                                    float cos_ratio_bound, const float* lut) {
  // The bound's test, multiplied out by z > 0 (the margin covers its rounding).
  const float focal_footprint = pixel_footprint * c.focal;
  if (focal_footprint * cos_ratio_bound < SingleLevelFootprint(c.first_level) * z) {
    return SampleSingleLevel(*c.view, c.first_level, u, v, lut);
  }
  const float cos_r = std::abs(n_dot_d) / std::sqrt(d2);
  return SampleFiltered(*c.view, c.first_level, u, v,
                        focal_footprint / z * std::min(cos_r / cos_v, kMaxFootprintCosRatio),
                        lut);  // SourceFootprint, in its order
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
