// The cheaper weightings of thesis §6.7 (Debevec, Yu, Borshukov 1998, "Efficient View-Dependent
// Image-Based Rendering with Projective Texture-Mapping"): the view selection (fitness, the k+1
// best visible photos, ULR's falloff) is evaluated at a few points per face instead of at every
// pixel, and each pixel interpolates the weights barycentrically:
//   kVertex      the face's three corners (per face-corner: the face's own normal and id);
//   kFace        its centroid, one set of weights for the whole face;
//   kSubdivided  the (N+1)(N+2)/2 vertices of an N x N barycentric subdivision of the face.
// Of the photos the pixel's corners weight, the k with the largest interpolated weights are kept,
// less the (k+1)-th's weight (so weights stay continuous where the k change, as with ULR's
// threshold). Each is then sampled at the pixel's own projection, with the per-pixel frame and
// visibility tests (weight 0 where it fails) times the sample's feather, and renormalised. A
// pixel left without weight is blended exactly (Composite's per-pixel path), so the cheaper modes
// never leave holes the exact one fills.
//
// At an evaluation point a photo is ruled out by the side test (a face is seen from one side)
// and, where the point projects inside the photo's frame, by its depth map; a point outside the
// frame (a corner off the virtual view, or one a photo crops) keeps the photo, since the
// pixels that sample it lie inside. The depth test there also accepts the face's id in any of
// the 3 x 3 depth texels around the point, or a pass ~2 depth texels towards the face's centroid:
// corners lie on silhouettes in the photo. So the photo
// a virtual camera coincides with has penalty ~0 at every point of every face it sees and takes
// weight -> 1 everywhere: rendering at a source camera reproduces that photo.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "render/compositor.h"
#include "render/rasterizer.h"
#include "render/render_options.h"

namespace vdtm {

// A photo's weight at an evaluation point (normalised over the point's photos).
struct WeightEntry {
  int32_t candidate = -1;  // index into the frame's candidates; -1 unused
  float weight = 0.0f;
};

// The view selection at surface point `p` (face `face`, unit `normal`) for the virtual camera at
// `virtual_center`: the k+1 best candidates by penalty that pass the side test and the depth
// test, the k best weighted by ULR's falloff and normalised to sum 1. `at_pixel`: a photo must
// also see p inside its frame (Composite's per-pixel selection); otherwise the evaluation-point
// tests above, with `inside` the face's centroid. Writes k + 1 entries to `out`: the k weighted (candidate -1 where fewer qualify)
// and the (k+1)-th, the threshold, with weight 0. `scratch` is reused between calls.
void EvaluateSelection(const std::vector<Candidate>& candidates, const glm::vec3& p,
                       const glm::vec3& normal, int32_t face, const glm::vec3& virtual_center,
                       const RenderOptions& options, bool at_pixel, const glm::vec3& inside,
                       std::vector<std::pair<float, int32_t>>* scratch, WeightEntry* out);

// The per-frame table: for every face the G-buffer sees, the weights at its evaluation points.
class InterpolatedWeights {
 public:
  // Evaluates the points of every face that `g` shows, faces in parallel; deterministic.
  // `options.weights` must not be kPixel.
  static InterpolatedWeights Build(const std::vector<Candidate>& candidates,
                                   const LocalMesh& mesh, const GBuffer& g,
                                   const glm::vec3& virtual_center, const RenderOptions& options);

  // The blend of one pixel (surface point `p` on `face`, `cos_v` and `pixel_footprint` as in
  // Composite). False when no weighted photo sees the point; the caller then blends exactly.
  // Its total weight is that of normalised weights times feathers: at most 1. `lut`:
  // SrgbDecodeTable(), which the caller holds for all its pixels.
  bool Blend(const std::vector<Candidate>& candidates, const LocalMesh& mesh, int32_t face,
             const glm::vec3& p, const glm::vec3& normal, float cos_v, float pixel_footprint,
             const float* lut, PixelBlend* out) const;

  int points_per_face() const { return points_per_face_; }
  // The selection at evaluation point `point` of `face` (k + 1 entries, as EvaluateSelection
  // writes them); null for a face the frame does not see.
  const WeightEntry* At(int32_t face, int point) const;

 private:
  WeightMode mode_ = WeightMode::kVertex;
  int n_ = 1;  // subdivisions per edge (kVertex: 1)
  int points_per_face_ = 3;
  int k_ = 1;
  std::vector<int32_t> slot_;         // per face: its row in entries_, -1 if not seen
  std::vector<WeightEntry> entries_;  // slots x points x (k + 1)
};

}  // namespace vdtm
