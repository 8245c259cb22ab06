// The viewer's sources (src/web/site: index.html, viewer.js, the GLSL shaders), embedded in the
// binary at build time (cmake/embed_files.cmake) so that an installed vdtm finds them.
#pragma once

#include <cstddef>
#include <vector>

namespace vdtm {

struct WebAsset {
  const char* name;  // file name in the site, e.g. "viewer.js"
  const unsigned char* data;
  size_t size;
};

const std::vector<WebAsset>& WebAssets();

}  // namespace vdtm
