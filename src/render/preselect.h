// Per-frame pre-selection of the candidate photos (thesis §6.7; the cheaper method of Debevec,
// Yu, Borshukov 1998): with many photos most can never win a pixel of a given frame, yet the
// per-pixel loop would project the surface into each. So each frame first runs the exact
// per-pixel selection (EvaluateSelection: frame, side, depth map, the k+1 best by fitness) at a
// sparse grid of the surface points the frame sees (its G-buffer, about 1000 of them), and ranks
// the photos by
//   1. the number of sample points whose k+1 selected photos include them (agreement of their
//      viewing directions with the virtual camera's, where they see the surface),
//   2. the sum of their normalised weights there,
//   3. the number of sample points inside their frame and on the seen side (frustum overlap),
// then the candidate index. The first `cap` are kept, in their original order. A photo no sample
// selects is kept only while the cap leaves room; one whose frustum misses every sample comes
// last. The per-pixel loop then runs over at most `cap` photos: frame time no longer grows with
// the number of photos, only the sparse pass does.
#pragma once

#include <cstddef>
#include <vector>

#include <glm/glm.hpp>

#include "render/compositor.h"
#include "render/rasterizer.h"
#include "render/render_options.h"

namespace vdtm {

// The same indices, best first (the order of the ranking above); all of them, in their order,
// when the cap keeps all.
std::vector<size_t> RankCandidates(const std::vector<Candidate>& candidates, const GBuffer& g,
                                   const glm::vec3& virtual_center, const RenderOptions& options,
                                   int cap);

// Indices into `candidates` (increasing) of the at most `cap` photos to keep for the frame `g`
// (rasterised from `mesh` by the virtual camera at `virtual_center`). `cap` <= 0 or >= the number
// of candidates keeps all, and the frame is then exactly the one without pre-selection.
// Deterministic (the sample points run in parallel, their votes are summed in order).
std::vector<size_t> PreselectCandidates(const std::vector<Candidate>& candidates,
                                        const GBuffer& g, const glm::vec3& virtual_center,
                                        const RenderOptions& options, int cap);

// The finest colour level each candidate is sampled at in the frame `g` (seen from
// `virtual_center`, focal length `virtual_focal` pixels): at the same sparse surface samples as
// preselection, the exact selection (EvaluateSelection) gives the photos a pixel there blends;
// each photo's level is the one SampleFiltered picks for its smallest footprint
// (SourceFootprint) where it is blended (footprints vary smoothly over a surface; a pixel between
// samples that would want a finer level samples this one). Where a photo sees the surface at a grazing angle it is not
// blended, and its foreshortened footprint does not drag in its finest level (a 1280 x 720
// frame of 24 MP photos needed 3.7 GB at level 0 that way, 0.9 GB at its real levels). A photo
// blended at no sample gets the finest level of the others (when no sample blends any, the level
// of a direction's footprint, for the environment); 0 without mip levels. The frame
// samples no level finer than this (SampleFiltered's first_level), so what it loads, and its
// pixels, depend only on the frame, never on what happens to be resident.
std::vector<int> FinestLevels(const std::vector<Candidate>& candidates, const GBuffer& g,
                              const glm::vec3& virtual_center, float virtual_focal,
                              const RenderOptions& options);

}  // namespace vdtm
