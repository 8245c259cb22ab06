// A picture of a proxy over a photograph, for checking a fit by eye: each primitive's visible
// surface tinted in its own colour, outlines where the visible primitive changes, by casting the
// photograph's own (distorted) pixel rays at the primitives.
#pragma once

#include <vector>

#include "core/image.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "proxy/primitive.h"

namespace vdtm {

// `photo`: 3-channel linear RGB of the camera's size (VDTM_CHECKed). Returns a linear RGB image.
FloatImage OverlayProxy(const FloatImage& photo, const Camera& camera, const Rigid3d& cam_from_world,
                        const std::vector<ProxyPrimitive>& primitives);

}  // namespace vdtm
