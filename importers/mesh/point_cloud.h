// Point clouds in PLY (COLMAP's fused.ply from stereo fusion): only counted, never rendered.
#pragma once

#include <cstdint>
#include <filesystem>

namespace vdtm {

// The number of vertices a PLY file declares (its header alone is read). Throws InputError
// naming the file for a bad header or one without a vertex element.
uint64_t PlyVertexCount(const std::filesystem::path& path);

}  // namespace vdtm
