// The proxy resampled finely enough to carry relief: every face becomes a triangular grid whose
// edges are at most its target length, and faces sharing an edge share that edge's vertices, so
// the mesh stays closed where it was closed whatever each vertex is later displaced by (no
// T-junctions, no cracks). A face's grid has as many segments as its longest edge needs; on a
// shorter edge of the face the grid's border points snap to that edge's own vertices, which
// keeps the border conforming (the snapped triangles that collapse are dropped; the map from
// grid to face is monotone along each edge, so none folds over).
//
// Vertices that must stay where they are (kept by fusion, relief_fusion.h) are marked: those on
// the proxy's boundary edges, on its creases (the faces either side meet at more than
// `crease_deg`) and on non-manifold edges, where a displacement along one normal would tear or
// bend the other face.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/mesh.h"

namespace vdtm {

struct ReliefGrid {
  TriangleMesh mesh;
  std::vector<uint8_t> fixed;   // per vertex: 1 = stays where it is
  std::vector<glm::dvec3> normal;  // per vertex: unit, the proxy's (mean of the faces met)
};

// `target_edge[f]` is face f's longest allowed edge (world units; +inf leaves it as it is), and
// no edge is split into more than `max_segments`.
ReliefGrid SubdivideForRelief(const TriangleMesh& proxy, const std::vector<double>& target_edge,
                              int max_segments, double crease_deg = 10.0);

// Faces SubdivideForRelief makes with these targets, before dropping collapsed ones.
size_t ReliefGridFaces(const TriangleMesh& proxy, const std::vector<double>& target_edge,
                       int max_segments);

}  // namespace vdtm
