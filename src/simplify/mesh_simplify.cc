#include "simplify/mesh_simplify.h"

#include <algorithm>
#include <limits>
#include <vector>

#include <meshoptimizer.h>

#include "core/error.h"

namespace vdtm {

SimplifiedMesh SimplifyMesh(const TriangleMesh& mesh, double max_error, size_t target_faces) {
  VDTM_CHECK(max_error >= 0.0);
  SimplifiedMesh out;
  if (mesh.faces.empty()) return out;
  const glm::dvec3 origin = ComputeBoundingBox(mesh).Center();
  std::vector<glm::vec3> positions(mesh.vertices.size());
  for (size_t v = 0; v < mesh.vertices.size(); ++v) positions[v] = glm::vec3(mesh.vertices[v] - origin);
  std::vector<unsigned int> indices(mesh.faces.size() * 3);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    for (int c = 0; c < 3; ++c) indices[3 * f + c] = mesh.faces[f][c];
  }

  // Welding: a mesh written with one vertex per face corner has no shared edges, and the
  // simplifier would treat every edge as a border.
  std::vector<unsigned int> remap(positions.size());
  const size_t unique = meshopt_generateVertexRemap(remap.data(), indices.data(), indices.size(),
                                                    positions.data(), positions.size(),
                                                    sizeof(glm::vec3));
  std::vector<glm::vec3> welded(unique);
  meshopt_remapVertexBuffer(welded.data(), positions.data(), positions.size(), sizeof(glm::vec3),
                            remap.data());
  meshopt_remapIndexBuffer(indices.data(), indices.data(), indices.size(), remap.data());

  const float scale = meshopt_simplifyScale(&welded[0].x, welded.size(), sizeof(glm::vec3));
  // An unbounded error (max_error = inf: a face target alone) is the largest float.
  const float relative =
      scale > 0.0f ? static_cast<float>(std::min(max_error / scale,
                                                 static_cast<double>(std::numeric_limits<float>::max())))
                   : 0.0f;
  std::vector<unsigned int> simplified(indices.size());
  float result_error = 0.0f;
  const size_t count = meshopt_simplify(simplified.data(), indices.data(), indices.size(),
                                        &welded[0].x, welded.size(), sizeof(glm::vec3),
                                        3 * target_faces, relative, 0, &result_error);
  simplified.resize(count);
  out.error = static_cast<double>(result_error) * scale;

  // Compact: the kept vertices in first-use order, at their original (double) positions.
  std::vector<glm::dvec3> welded_world(unique);
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (remap[v] != ~0u) welded_world[remap[v]] = mesh.vertices[v];  // ~0u: used by no face
  }
  constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> compact(unique, kUnused);
  for (size_t i = 0; i + 2 < simplified.size(); i += 3) {
    std::array<uint32_t, 3> face;
    for (int c = 0; c < 3; ++c) {
      const unsigned int v = simplified[i + c];
      if (compact[v] == kUnused) {
        compact[v] = static_cast<uint32_t>(out.mesh.vertices.size());
        out.mesh.vertices.push_back(welded_world[v]);
      }
      face[c] = compact[v];
    }
    out.mesh.faces.push_back(face);
  }
  // A collapse can flatten a face to zero area; the mesh readers' rule drops it.
  std::erase_if(out.mesh.faces, [&](const std::array<uint32_t, 3>& face) {
    return IsDegenerateFace(out.mesh, face);
  });
  return out;
}

}  // namespace vdtm
