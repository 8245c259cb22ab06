// Triangles for the renderer: each surface a grid of near-square cells (no slivers, and small
// enough for per-vertex view weights, thesis §6.7), counter-clockwise seen from the front (the
// side the cameras saw), with vertices on shared edges welded so a box comes out watertight.
#pragma once

#include <vector>

#include "geometry/mesh.h"
#include "proxy/primitive.h"

namespace vdtm {

// `cell` > 0: the target triangle leg, world units; at most 256 cells per side.
TriangleMesh MeshRectangle(const Rectangle& rect, double cell);
TriangleMesh MeshPrimitives(const std::vector<ProxyPrimitive>& primitives, double cell);

}  // namespace vdtm
