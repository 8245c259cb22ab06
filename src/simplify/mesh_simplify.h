// Simplifying a triangle mesh within a distance bound, with meshoptimizer's edge-collapse
// simplifier (meshopt_simplify: quadric error metrics, Garland and Heckbert 1997, "Surface
// Simplification Using Quadric Error Metrics"; topology kept). Debian packages it
// (libmeshoptimizer-dev); it simplifies a million triangles in about a second on one core.
// Compared with OpenMesh's decimater (not in Debian 12) and VCG's quadric decimation (MeshLab's;
// a header library without a Debian package), it needs no half-edge conversion and takes an error
// bound directly.
#pragma once

#include <cstddef>

#include "geometry/mesh.h"

namespace vdtm {

struct SimplifiedMesh {
  TriangleMesh mesh;
  // The deviation meshoptimizer reports for the result, world units: the square root of the
  // largest quadric error of a collapse (the distance of a kept vertex to the planes of the
  // original faces it stands for).
  double error = 0.0;
};

// `mesh` simplified until `max_error` (world units)
// would be exceeded or `target_faces` (0: as few as the bound allows) is reached, whichever comes
// first; unused vertices removed. Tight bounds are met tile by tile (mesh_simplify.cc: the
// simplifier's single-precision floor). Positions are handed to meshoptimizer as floats re-centred on
// the mesh's bounding box, so large (geo-registered) coordinates keep their precision. The
// file's connectivity is the topology: vertices at equal positions are not welded, which would
// join surfaces that only touch (a wall standing on another, its vertices on the other's grid)
// into non-manifold edges that no collapse may cross, and keep thousands of faces on planes.
SimplifiedMesh SimplifyMesh(const TriangleMesh& mesh, double max_error, size_t target_faces = 0);

}  // namespace vdtm
