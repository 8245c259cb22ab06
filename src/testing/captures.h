// Test support (header-only, for tests and benchmarks only): small synthetic captures.
#pragma once

#include "synth/synth.h"

namespace vdtm::testing {

// SynthOptions for a small capture: `photos` photos of width x height with `heldout` held-out
// views, `samples` rays per pixel; everything else at SynthOptions' defaults.
inline SynthOptions SmallCapture(int photos, int width, int height, int heldout,
                                 int samples = 1) {
  SynthOptions options;
  options.num_photos = photos;
  options.width = width;
  options.height = height;
  options.samples = samples;
  options.num_heldout = heldout;
  return options;
}

}  // namespace vdtm::testing
