#include "importers/mesh/point_cloud.h"

#include <fstream>
#include <string>

#include "core/error.h"
#include "importers/mesh/ply_header.h"

namespace vdtm {

uint64_t PlyVertexCount(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open PLY file");
  // A header is a few hundred bytes; 64 KiB holds any that declares a point cloud.
  std::string head(64 * 1024, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<size_t>(in.gcount()));
  const mesh_detail::PlyHeader header = mesh_detail::ParsePlyHeader(head, path.string());
  for (const mesh_detail::PlyElement& element : header.elements) {
    if (element.name == "vertex") return element.count;
  }
  throw InputError(path.string(), "PLY header declares no 'vertex' element; expected points");
}

}  // namespace vdtm
