// Format dispatch by extension, and the steps every mesh reader shares.
#include "importers/mesh/mesh_io.h"

#include <algorithm>
#include <cctype>
#include <fstream>

#include "core/error.h"
#include "importers/mesh/mesh_io_detail.h"

namespace vdtm {

size_t DropDegenerateFaces(TriangleMesh& mesh) {
  const auto degenerate = [&mesh](const std::array<uint32_t, 3>& face) {
    return IsDegenerateFace(mesh, face);
  };
  const auto kept_end = std::remove_if(mesh.faces.begin(), mesh.faces.end(), degenerate);
  const size_t dropped = static_cast<size_t>(mesh.faces.end() - kept_end);
  mesh.faces.erase(kept_end, mesh.faces.end());
  return dropped;
}

namespace mesh_detail {

void FinishRead(TriangleMesh& mesh, size_t polygons, const std::string& name,
                MeshReadReport* report) {
  const size_t dropped = DropDegenerateFaces(mesh);
  if (mesh.faces.empty()) {
    throw InputError(name, dropped == 0 ? std::string("mesh has no faces")
                                        : "mesh has no faces (all " + std::to_string(dropped) +
                                              " triangles are degenerate)");
  }
  if (report != nullptr) {
    report->polygons = polygons;
    report->triangles = mesh.faces.size();
    report->degenerate_dropped = dropped;
  }
}

}  // namespace mesh_detail

TriangleMesh ReadMesh(const std::filesystem::path& path, MeshReadReport* report) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  const bool is_ply = extension == ".ply";
  if (!is_ply && extension != ".obj") {
    throw InputError(path.string(), "unknown mesh format '" + path.extension().string() +
                                        "' (expected .ply or .obj)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open mesh file");
  return is_ply ? ReadPly(in, path.string(), report) : ReadObj(in, path.string(), report);
}

}  // namespace vdtm
