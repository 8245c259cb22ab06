// Surface samples for the photometric term (refine.h): points on the proxy seen by at least two
// photographs, chosen where the image has texture (a sample on a flat colour constrains
// nothing), with the photographs that see each one. Visibility uses the renderer's own depth
// maps ("shadow maps", render/source_view.h) and feather weights, so masks, pure-blue pixels,
// the frame border and the proxy's silhouettes are avoided exactly as rendering avoids them.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "core/image.h"
#include "geometry/mesh.h"
#include "refine/image_pyramid.h"
#include "scene/reconstruction.h"

namespace vdtm {

struct SurfaceSample {
  glm::dvec3 point_in_world{0.0};
  std::vector<uint32_t> photos;  // indices into the model's images, the first being its source
  bool heldout = false;          // kept out of the fit, scored afterwards (--free auto)
};

struct SurfaceSampleOptions {
  int max_samples = 20000;
  double heldout_fraction = 0.2;
  // Margin from the frame, full-resolution pixels (the coarsest level's bicubic support).
  double border_pixels = 8.0;
  // Least feather weight at a sample's projection for a photo to count as seeing it.
  float min_feather = 0.5f;
  uint64_t seed = 1;
};

// `photos[i]` (8-bit sRGB RGB, as a project's photos are loaded: render_io/project_render.h) and
// `validity[i]` (1 byte per pixel, 1 = usable; may be null or empty for all-valid) belong to
// model.images[i]; `pyramids[i]` is that photo's grey pyramid (texture is measured on its level
// 0). The photos are prepared as the renderer prepares its sources (depth maps, feather weights)
// and dropped before this returns.
std::vector<SurfaceSample> SelectSurfaceSamples(const Reconstruction& model,
                                                const TriangleMesh& mesh,
                                                const std::vector<const Image8*>& photos,
                                                const std::vector<const std::vector<uint8_t>*>& validity,
                                                const std::vector<const GreyPyramid*>& pyramids,
                                                const SurfaceSampleOptions& options);

}  // namespace vdtm
