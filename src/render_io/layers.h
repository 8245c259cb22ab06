// Diagnostic images of one rendered frame (`vdtm render --layers DIR`):
//   total_weight.exr   the sum of blending weights per pixel (linear float, 0 off the surface)
//   total_weight.png   the same, log-scaled to [0, 1] for viewing
//   top_photo.png      the most-weighted photo per pixel in false colour; top_photo_legend.txt
//                      lists "index colour name" per photo and top_photo_legend.png shows the
//                      colours as swatches, one row per photo
//   contributors.png   the number of photos with non-zero weight, grey, k = white
//   holes.png          white: filled by hole filling; grey: hole left empty; black: otherwise
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "render/render_options.h"

namespace vdtm {

// A distinct display colour (sRGB in [0, 1]) for photo `index` (golden-ratio hues).
glm::vec3 FalseColour(int index);

// Writes the layers into `dir` (created if missing). `source_names[i]` names source i.
void WriteRenderLayers(const std::filesystem::path& dir, const RenderResult& result,
                       const std::vector<std::string>& source_names, int k);

}  // namespace vdtm
