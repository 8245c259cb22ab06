// Midpoint subdivision of a triangle mesh: the same surface in more faces (the stand-in for a
// dense mesher's output in tests and benchmarks of big proxies, simplify/).
#pragma once

#include "geometry/mesh.h"

namespace vdtm {

// `levels` times: each triangle becomes four (its corners and edge midpoints, the midpoint of an
// edge shared by the faces on both sides), the surface unchanged; 4^levels times the faces.
// Orientation and face order (by parent) are kept.
TriangleMesh SubdivideMesh(const TriangleMesh& mesh, int levels);

}  // namespace vdtm
