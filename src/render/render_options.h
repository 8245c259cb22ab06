// Options and results of rendering one frame (see renderer.h for the algorithm).
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "render/fitness.h"
#include "render/hole_fill.h"
#include "render/rasterizer.h"
#include "render/source_view.h"

namespace vdtm {

// How samples are combined. kViewDependent is the method; the others are the baselines the
// evaluation compares it against.
enum class BlendMode {
  kViewDependent,  // k best by fitness, ULR weights x feather
  kNearestPhoto,   // one photo for the whole frame: the one whose centre is nearest
  kBestPerFace,    // one photo per face, chosen without regard to the viewer (a baked atlas)
  kAverage,        // unweighted mean of every photo that sees the point
};

// Where the view-dependent weights (fitness, the k+1 visible best, ULR falloff) are evaluated
// (thesis §6.7; Debevec, Yu, Borshukov 1998). Every mode samples each weighted photo at the
// pixel's own projection and keeps the per-pixel visibility test; see vertex_weights.h.
enum class WeightMode {
  kPixel,       // exactly, at every pixel
  kVertex,      // at each visible face's corners, interpolated barycentrically
  kFace,        // once per visible face, at its centroid
  kSubdivided,  // at the vertices of an N x N barycentric subdivision of each face, interpolated
};

// RenderOptions::preselect: the cap follows k (see PreselectCap).
inline constexpr int kPreselectAuto = -1;

struct RenderOptions {
  int k = 4;  // photos blended per pixel
  FitnessMetric fitness = FitnessMetric::kThesis;
  BlendMode blend = BlendMode::kViewDependent;
  // ULR's stability epsilon, in penalty units (dimensionless): a view with D below it counts as
  // coincident with the virtual camera.
  float epsilon = 1e-6f;
  // Visibility bias in depth-map pixels: a point is visible in a photo when its depth there is
  // within z * (bias / f_depthmap) * (1 + tan(incidence)) of the depth map (scale-free).
  float depth_bias_pixels = 1.5f;
  bool fill_holes = true;
  // The deepest hole filled, as a fraction of the frame's diagonal (hole_fill.h: the largest
  // distance, in pixels, from a hole pixel to the nearest photographed one); deeper holes stay
  // transparent. 1 fills every hole.
  double fill_limit = 0.02;
  SourceViewOptions source;
  // Weights per pixel (exact) or interpolated from per-face evaluation points (kViewDependent
  // only; the baselines choose per frame or per face already).
  WeightMode weights = WeightMode::kPixel;
  int subdivide = 4;  // N of WeightMode::kSubdivided, in [1, 32]
  // Candidate photos kept per frame (kViewDependent only; preselect.h): 0 keeps all, N >= 1 at
  // most N, kPreselectAuto the cap PreselectCap() gives.
  int preselect = kPreselectAuto;
  // Render the background at infinity where no surface colour is (environment.h) into
  // RenderResult::environment.
  bool environment = false;
  // Subsamples per output pixel along each axis, in [1, 4]: the frame is rendered at s times the
  // output size and box-filtered down, alpha-aware (renderer.h).
  int supersample = 1;
  // Exposure compensation (exposure.h): a gain per photo and channel, estimated where a
  // project's sources are added (AddProjectSources) and divided out of every sample.
  bool exposure = true;

  bool Validate(std::string* why) const;
  // The resolved candidate cap: 0 = keep all; auto = max(4 (k + 1), 16). Measured on `vdtm synth`
  // captures (k = 4, 8 held-out views): caps 8/12/16/20 lose 0.22/0.12/-0.03/0.00 dB of covered
  // PSNR against all of 24 photos and 0.48/0.31/0.19/0.09 dB against all of 96 (wide views use
  // 20-85 different photos), so the auto cap is 20 for k = 4.
  int PreselectCap() const;
};

// One rendered frame. `color` is RGBA in linear light with straight alpha: alpha 1 on the
// proxy's surface where a colour exists (blended or filled), 0 elsewhere (colour 0 there).
struct RenderResult {
  FloatImage color;
  std::vector<PixelState> state;
  std::vector<float> total_weight;  // sum of blending weights before normalisation
  std::vector<int32_t> top_source;  // index of the most-weighted source, -1 where none
  std::vector<uint8_t> contributors;  // sources with non-zero weight
  // RenderOptions::environment: RGBA premultiplied, the photos' view of the environment at
  // infinity where `state` is kEmpty or kHole (alpha: where a photo saw the direction); else
  // empty.
  FloatImage environment;
  GBuffer gbuffer;
  // Photos preselection kept but the memory budget left out of this frame (renderer.h); 0 when
  // the frame is the one an unlimited budget renders.
  int dropped_for_budget = 0;

  // Every field but the G-buffer sized for `width` x `height` and emptied (transparent, kEmpty,
  // no weight, no source), reusing the memory.
  void ClearLayers(int width, int height) {
    SizeLayers(width, height);
    ClearPixels(0, static_cast<size_t>(width) * height);
  }
  // Every field but the G-buffer sized for `width` x `height`, their pixels left as they were
  // (for a caller that writes or clears every pixel, ClearPixels), reusing the memory.
  void SizeLayers(int width, int height) {
    const size_t pixels = static_cast<size_t>(width) * height;
    color.width = width;
    color.height = height;
    color.channels = 4;
    color.data.resize(pixels * 4);
    state.resize(pixels);
    total_weight.resize(pixels);
    top_source.resize(pixels);
    contributors.resize(pixels);
    environment = FloatImage();
  }
  // Pixels [begin, end) emptied, as ClearLayers leaves them.
  void ClearPixels(size_t begin, size_t end) {
    std::fill(color.data.begin() + 4 * begin, color.data.begin() + 4 * end, 0.0f);
    std::fill(state.begin() + begin, state.begin() + end, PixelState::kEmpty);
    std::fill(total_weight.begin() + begin, total_weight.begin() + end, 0.0f);
    std::fill(top_source.begin() + begin, top_source.begin() + end, -1);
    std::fill(contributors.begin() + begin, contributors.begin() + end, 0);
  }
};

}  // namespace vdtm
