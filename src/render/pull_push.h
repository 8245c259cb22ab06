// Smooth filling of an image's gaps by pull-push (Gortler, Grzeszczuk, Szeliski, Cohen 1996,
// "The Lumigraph", §3.3): the image is averaged down a pyramid, each level weighting its pixels
// by their coverage (alpha), and pushed back up, each pixel keeping its own colour to the extent
// it is covered and taking the coarser level's, interpolated bilinearly, for the rest. A gap
// becomes a smooth interpolation of the colours around it, without the streaks that growing it
// ring by ring from its border draws across a wide one (hole_fill.h is for the proxy's surface,
// where a face's own colours should fill it). For the environment's sky and far scenery.
#pragma once

#include "core/image.h"

namespace vdtm {

// `rgba`: 4 channels, colour premultiplied by alpha in [0, 1]. Every pixel within `max_depth`
// pixels (Euclidean distance to the nearest pixel of alpha > 0) becomes opaque: its premultiplied
// colour plus (1 - alpha) times the pull-push estimate; farther ones, and every pixel of an
// image without any coverage, are left as they are. Pixels of alpha 1 are unchanged.
void PullPushFill(FloatImage* rgba, double max_depth);

}  // namespace vdtm
