// Hole filling (thesis §6.5.3): a surface pixel that no photograph saw takes the mean colour of
// its already-coloured 8-neighbours, one ring of pixels per pass (every pass reads the previous
// pass's state, so the result does not depend on scan order). First only neighbours on the same
// face are used, so a façade's holes fill from the façade, then any coloured neighbour.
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
// Hole pixels that FillHoles reaches become kFilled; unreachable ones (a face region with no
// coloured pixel at all on an image without any colour) stay kHole.
void FillHoles(const std::vector<int32_t>& face_id, FloatImage* color,
               std::vector<PixelState>* state);

}  // namespace vdtm
