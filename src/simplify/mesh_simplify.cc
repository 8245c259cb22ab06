#include "simplify/mesh_simplify.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>
#include <vector>

#include <meshoptimizer.h>
#include <tbb/parallel_for.h>

#include "core/error.h"

namespace vdtm {
namespace {

constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();

// meshoptimizer 0.18 evaluates its quadrics in single precision, in coordinates rescaled to the
// unit cube of the vertices it is given: the expanded form v'Av + 2b'v + c cancels to a residual
// of about 3e-4 of the extent even on exact planes (zeux/meshoptimizer pull request 1062), so a
// bound below that never lets a plane simplify. Bounds tighter than kRelativeFloor of the
// extent are therefore met tile by tile: cubes of max_error / kRelativeFloor, each simplified
// alone with its cut locked, then again on cubes shifted by 1/2, 1/4 and 3/4 of a tile, so each
// pass's cuts lie inside the next one's tiles. On sample_project's proxy subdivided to 1.3M
// faces (bound 2.1 mm, tiles of 2.1 m) the passes leave 14.3k faces after two, 7.8k after four;
// one untiled call leaves 506k.
constexpr double kRelativeFloor = 1e-3;

struct Pass {
  std::vector<std::array<uint32_t, 3>> faces;  // indices into the mesh's vertices
  double error = 0.0;                          // the largest error of any tile, world units
};

// Simplifies `faces` (indices into `vertices`) as one mesh, re-centred on its own bounding box;
// `lock_border` keeps the vertices on its border where they are (a tile's cut).
Pass SimplifyPiece(const std::vector<glm::dvec3>& vertices,
                   const std::vector<std::array<uint32_t, 3>>& faces, double max_error,
                   size_t target_faces, bool lock_border) {
  std::vector<uint32_t> global;  // local -> global
  std::map<uint32_t, uint32_t> local;
  std::vector<unsigned int> indices;
  indices.reserve(faces.size() * 3);
  for (const auto& face : faces) {
    for (uint32_t v : face) {
      const auto [it, added] = local.try_emplace(v, static_cast<uint32_t>(global.size()));
      if (added) global.push_back(v);
      indices.push_back(it->second);
    }
  }
  BoundingBox box;
  for (uint32_t v : global) box.Extend(vertices[v]);
  const glm::dvec3 origin = box.Center();
  std::vector<glm::vec3> positions(global.size());
  for (size_t i = 0; i < global.size(); ++i) positions[i] = glm::vec3(vertices[global[i]] - origin);

  const float scale = meshopt_simplifyScale(&positions[0].x, positions.size(), sizeof(glm::vec3));
  // An unbounded error (max_error = inf: a face target alone) is the largest float.
  const float relative =
      scale > 0.0f ? static_cast<float>(std::min(max_error / scale,
                                                 static_cast<double>(std::numeric_limits<float>::max())))
                   : 0.0f;
  std::vector<unsigned int> simplified(indices.size());
  float result_error = 0.0f;
  const size_t count = meshopt_simplify(simplified.data(), indices.data(), indices.size(),
                                        &positions[0].x, positions.size(), sizeof(glm::vec3),
                                        3 * target_faces, relative,
                                        lock_border ? meshopt_SimplifyLockBorder : 0, &result_error);
  Pass out;
  out.error = static_cast<double>(result_error) * scale;
  out.faces.reserve(count / 3);
  for (size_t i = 0; i + 2 < count; i += 3) {
    out.faces.push_back({global[simplified[i]], global[simplified[i + 1]], global[simplified[i + 2]]});
  }
  return out;
}

// One pass over cubes of side `tile`, shifted by `shift` along every axis.
Pass SimplifyTiles(const std::vector<glm::dvec3>& vertices,
                   const std::vector<std::array<uint32_t, 3>>& faces, double max_error,
                   const BoundingBox& box, double tile, double shift) {
  using Cell = std::tuple<int64_t, int64_t, int64_t>;
  std::map<Cell, std::vector<std::array<uint32_t, 3>>> cells;
  for (const auto& face : faces) {
    const glm::dvec3 c =
        (vertices[face[0]] + vertices[face[1]] + vertices[face[2]]) / 3.0 - box.min + shift;
    cells[{static_cast<int64_t>(std::floor(c.x / tile)), static_cast<int64_t>(std::floor(c.y / tile)),
           static_cast<int64_t>(std::floor(c.z / tile))}]
        .push_back(face);
  }
  std::vector<const std::vector<std::array<uint32_t, 3>>*> pieces;
  for (const auto& [cell, piece] : cells) pieces.push_back(&piece);
  std::vector<Pass> results(pieces.size());
  // Each tile writes its own result; nothing throws in the region.
  tbb::parallel_for(size_t{0}, pieces.size(), [&](size_t i) {
    results[i] = SimplifyPiece(vertices, *pieces[i], max_error, 0, true);
  });
  Pass out;
  for (const Pass& r : results) {
    out.faces.insert(out.faces.end(), r.faces.begin(), r.faces.end());
    out.error = std::max(out.error, r.error);
  }
  return out;
}

}  // namespace

SimplifiedMesh SimplifyMesh(const TriangleMesh& mesh, double max_error, size_t target_faces) {
  VDTM_CHECK(max_error >= 0.0);
  SimplifiedMesh out;
  if (mesh.faces.empty()) return out;
  const BoundingBox box = ComputeBoundingBox(mesh);
  const double extent = std::max({box.Extent().x, box.Extent().y, box.Extent().z});
  double edges = 0.0;
  for (const auto& [a, b, c] : mesh.faces) {
    edges += glm::length(mesh.vertices[a] - mesh.vertices[b]) +
             glm::length(mesh.vertices[b] - mesh.vertices[c]) +
             glm::length(mesh.vertices[c] - mesh.vertices[a]);
  }
  const double mean_edge = edges / (3.0 * static_cast<double>(mesh.faces.size()));
  // Tiles a few faces across lock most of their vertices: then one call, whose floor may still
  // let exactly representable planes simplify.
  constexpr double kMinTileEdges = 8.0;
  Pass pass;
  if (target_faces > 0 || max_error >= kRelativeFloor * extent || max_error <= 0.0 ||
      max_error / kRelativeFloor < kMinTileEdges * mean_edge) {
    pass = SimplifyPiece(mesh.vertices, mesh.faces, max_error, target_faces, false);
  } else {
    const double tile = max_error / kRelativeFloor;
    pass = SimplifyTiles(mesh.vertices, mesh.faces, max_error, box, tile, 0.0);
    for (double shift : {0.5, 0.25, 0.75}) {
      const double error = pass.error;
      pass = SimplifyTiles(mesh.vertices, pass.faces, max_error, box, tile, shift * tile);
      pass.error = std::max(pass.error, error);
    }
  }
  out.error = pass.error;

  // Compact: the kept vertices in first-use order, at their original (double) positions.
  std::vector<uint32_t> compact(mesh.vertices.size(), kUnused);
  for (auto face : pass.faces) {
    for (uint32_t& v : face) {
      if (compact[v] == kUnused) {
        compact[v] = static_cast<uint32_t>(out.mesh.vertices.size());
        out.mesh.vertices.push_back(mesh.vertices[v]);
      }
      v = compact[v];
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
