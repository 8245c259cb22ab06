// Output supersampling (thesis §6.7's "lower output resolution and supersampling"): a frame is
// rendered at s x s subsamples per pixel and box-filtered to the output, alpha-aware.
#pragma once

#include "render/render_options.h"

namespace vdtm {

// Reduces `fine` (s times the output size along each axis) to `out`, every field but the
// G-buffer: per output pixel over its s x s subsamples,
//   alpha        the covered fraction (subsamples with alpha 1: blended or filled);
//   colour       the mean colour of the covered subsamples (straight alpha), 0 where none;
//   state        kColoured if any subsample is, else kFilled, else kHole, else kEmpty;
//   total_weight the mean over the blended subsamples;
//   top_source   the most frequent among the blended subsamples (ties: the lower index);
//   contributors the most among the subsamples.
// `out`'s memory is reused.
void BoxDownsample(const RenderResult& fine, int s, RenderResult* out);
// The plain s x s box mean of every channel (images without alpha semantics, e.g. the
// environment, whose alpha is a coverage to average).
FloatImage BoxDownsampleImage(const FloatImage& fine, int s);

}  // namespace vdtm
