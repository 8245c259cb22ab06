// --align-mesh: the similarity that moves a proxy from elsewhere onto a model's sparse points,
// by point-to-plane ICP (Chen & Medioni 1992, "Object modelling by registration of multiple
// range images"): each point is paired with the nearest point of the moved proxy, the pairs'
// point-to-plane distances are minimised over (rotation, translation, log scale) with a Cauchy
// loss (Ceres), and the pairing is redone until the motion stops.
#pragma once

#include <glm/glm.hpp>
#include <vector>

#include "geometry/mesh.h"
#include "refine/similarity.h"

namespace vdtm {

// Distance from p to the nearest point of the triangle (a, b, c), and that point
// (Ericson 2004, "Real-Time Collision Detection", §5.1.5).
glm::dvec3 ClosestPointOnTriangle(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b,
                                  const glm::dvec3& c);

struct MeshAlignment {
  Similarity3d aligned_from_mesh;       // world -> world
  double median_distance_before = 0.0;  // point to proxy, model units
  double median_distance_after = 0.0;
  int iterations = 0;
};

// Uses at most `max_points` of `points_in_world` (evenly strided). Returns the identity when the
// mesh has no faces or there are fewer than 10 points.
MeshAlignment AlignMeshToPoints(const TriangleMesh& mesh,
                                const std::vector<glm::dvec3>& points_in_world,
                                int max_points = 4000);

// Distance from each point to the nearest face of the mesh (brute force, parallel).
std::vector<double> PointToMeshDistances(const TriangleMesh& mesh,
                                         const std::vector<glm::dvec3>& points);

}  // namespace vdtm
