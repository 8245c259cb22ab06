// Hole filling (thesis §6.5.3): a surface pixel that no photograph saw takes the mean colour of
// its already-coloured 8-neighbours, one ring of pixels per pass (every pass reads the previous
// pass's state, so the result does not depend on scan order). First only neighbours on the same
// face are used, so a façade's holes fill from the façade, then any coloured neighbour. A face
// is the planar polygon the triangles came from (`face_region`: PlanarRegions of the mesh, so a
// quad's unseen triangle fills from its seen one, not across the crease beside it).
#pragma once

#include <cstdint>
#include <vector>

#include "core/image.h"

namespace vdtm {

enum class PixelState : uint8_t {
  kEmpty = 0,    // no proxy surface here (background, stays transparent)
  kColoured = 1,  // blended from photographs
  kHole = 2,     // proxy surface, no photograph saw it
  kFilled = 3,   // a hole pixel coloured by FillHoles
};

// `color` has >= 3 channels (the first three are filled); `face_id` one entry per pixel.
// Hole pixels that FillHoles reaches become kFilled; holes deeper than `max_depth` (< 0: no
// limit) and unreachable ones (an image without any colour) stay kHole.
// `face_region` (may be null: each triangle its own face) maps face ids to regions.
void FillHoles(const std::vector<int32_t>& face_id, FloatImage* color,
               std::vector<PixelState>* state, int max_depth = -1,
               const std::vector<int32_t>* face_region = nullptr);

// The depth limit for a frame of `width` x `height` pixels: `fraction` of its diagonal (< 0 or
// infinite: no limit).
int FillDepthLimit(int width, int height, double fraction);

}  // namespace vdtm
