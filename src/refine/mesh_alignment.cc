#include "refine/mesh_alignment.h"

#include <ceres/ceres.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/statistics.h"
#include "refine/cost_functions.h"

namespace vdtm {

glm::dvec3 ClosestPointOnTriangle(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b,
                                  const glm::dvec3& c) {
  const glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const glm::dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const glm::dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denominator = va + vb + vc;
  if (!(std::abs(denominator) > 0.0)) return a;  // degenerate triangle
  const double v = vb / denominator, w = vc / denominator;
  return a + ab * v + ac * w;
}

namespace {

struct Nearest {
  glm::dvec3 point{0.0};
  size_t face = 0;
  double distance = std::numeric_limits<double>::infinity();
};

Nearest NearestOnMesh(const std::vector<glm::dvec3>& vertices,
                      const std::vector<std::array<uint32_t, 3>>& faces, const glm::dvec3& p) {
  Nearest best;
  for (size_t f = 0; f < faces.size(); ++f) {
    const glm::dvec3 q = ClosestPointOnTriangle(p, vertices[faces[f][0]], vertices[faces[f][1]],
                                                vertices[faces[f][2]]);
    const double d = glm::length(q - p);
    if (d < best.distance) best = {q, f, d};
  }
  return best;
}

// The points and the mesh, re-centred on the points' centroid.
struct CentredData {
  glm::dvec3 center{0.0};
  std::vector<glm::dvec3> points;    // at most max_points of them, evenly strided
  std::vector<glm::dvec3> vertices;
  std::vector<glm::dvec3> normals;   // unit, per face; 0 for a degenerate face
};

CentredData Centre(const TriangleMesh& mesh, const std::vector<glm::dvec3>& points_in_world,
                   int max_points) {
  const size_t stride =
      std::max<size_t>(1, points_in_world.size() / static_cast<size_t>(std::max(1, max_points)));
  // Re-centred on the points' centroid, so the rotation acts about the data, not a far origin.
  CentredData data;
  glm::dvec3& center = data.center;
  std::vector<glm::dvec3>& points = data.points;
  for (size_t i = 0; i < points_in_world.size(); i += stride) points.push_back(points_in_world[i]);
  for (const glm::dvec3& p : points) center += p;
  center /= static_cast<double>(points.size());
  for (glm::dvec3& p : points) p -= center;
  std::vector<glm::dvec3>& vertices = data.vertices;
  vertices.resize(mesh.vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) vertices[i] = mesh.vertices[i] - center;
  data.normals.assign(mesh.faces.size(), glm::dvec3(0.0));
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& face = mesh.faces[f];
    const glm::dvec3 n =
        glm::cross(vertices[face[1]] - vertices[face[0]], vertices[face[2]] - vertices[face[0]]);
    const double length = glm::length(n);
    if (length > 0.0) data.normals[f] = n / length;
  }
  return data;
}

// Parameters of aligned_from_mesh in the centred frame.
struct AlignmentParameters {
  double rotation[4] = {1.0, 0.0, 0.0, 0.0};
  double translation[3] = {0.0, 0.0, 0.0};
  double log_scale = 0.0;

  Similarity3d Current() const {
    Similarity3d s;
    s.scale = std::exp(log_scale);
    s.rotation = glm::normalize(glm::dquat(rotation[0], rotation[1], rotation[2], rotation[3]));
    s.translation = glm::dvec3(translation[0], translation[1], translation[2]);
    return s;
  }
};

// Pairs each point with its nearest point of the moved mesh (*nearest); returns the median
// distance.
double Associate(const CentredData& data, const std::vector<std::array<uint32_t, 3>>& faces,
                 const Similarity3d& aligned_from_mesh, std::vector<Nearest>* nearest_out) {
  std::vector<Nearest>& nearest = *nearest_out;
  const std::vector<glm::dvec3>& points = data.points;
  // Nearest point of the moved mesh = the moved nearest point of the mesh to the point moved
  // back; distances scale by s.
  const Similarity3d mesh_from_aligned = aligned_from_mesh.Inverse();
  tbb::parallel_for(size_t{0}, points.size(), [&](size_t i) {
    nearest[i] = NearestOnMesh(data.vertices, faces, mesh_from_aligned * points[i]);
    nearest[i].distance *= aligned_from_mesh.scale;
  });
  std::vector<double> d(points.size());
  for (size_t i = 0; i < points.size(); ++i) d[i] = nearest[i].distance;
  return Median(d);
}

// One Ceres solve of the pairs' point-to-plane distances (scaled by 1 / sigma, Cauchy loss).
void SolvePointToPlane(const CentredData& data, const std::vector<Nearest>& nearest, double sigma,
                       AlignmentParameters* parameters) {
  double* rotation = parameters->rotation;
  double* translation = parameters->translation;
  ceres::Problem problem;
  for (size_t i = 0; i < data.points.size(); ++i) {
    const glm::dvec3& point = data.points[i];
    const double p[3] = {point.x, point.y, point.z};
    const double q[3] = {nearest[i].point.x, nearest[i].point.y, nearest[i].point.z};
    const glm::dvec3& n = data.normals[nearest[i].face];
    const double nn[3] = {n.x, n.y, n.z};
    problem.AddResidualBlock(PointToPlaneCost::Create(p, q, nn, sigma),
                             new ceres::CauchyLoss(1.0), rotation, translation,
                             &parameters->log_scale);
  }
  problem.SetManifold(rotation, new ceres::QuaternionManifold);
  ceres::Solver::Options options;
  options.max_num_iterations = 20;
  options.linear_solver_type = ceres::DENSE_QR;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
}

}  // namespace

std::vector<double> PointToMeshDistances(const TriangleMesh& mesh,
                                         const std::vector<glm::dvec3>& points) {
  std::vector<double> distances(points.size(), std::numeric_limits<double>::infinity());
  if (mesh.faces.empty()) return distances;
  tbb::parallel_for(size_t{0}, points.size(), [&](size_t i) {
    distances[i] = NearestOnMesh(mesh.vertices, mesh.faces, points[i]).distance;
  });
  return distances;
}

MeshAlignment AlignMeshToPoints(const TriangleMesh& mesh,
                                const std::vector<glm::dvec3>& points_in_world, int max_points) {
  MeshAlignment result;
  if (mesh.faces.empty() || points_in_world.size() < 10) return result;
  const CentredData data = Centre(mesh, points_in_world, max_points);
  const glm::dvec3 center = data.center;

  AlignmentParameters parameters;
  std::vector<Nearest> nearest(data.points.size());
  double median = Associate(data, mesh.faces, parameters.Current(), &nearest);
  result.median_distance_before = median;
  BoundingBox box = ComputeBoundingBox(mesh);
  box.min -= center;
  box.max -= center;
  const double size = std::max(box.Diagonal(), 1e-300);
  for (int iteration = 0; iteration < 20; ++iteration) {
    const double sigma = std::max(median, 1e-6 * size);
    const Similarity3d before = parameters.Current();
    SolvePointToPlane(data, nearest, sigma, &parameters);
    const Similarity3d after = parameters.Current();
    median = Associate(data, mesh.faces, after, &nearest);
    result.iterations = iteration + 1;
    // Stop when the proxy's bounding box moves by less than 1e-6 of its size.
    const double motion = glm::length(after * box.min - before * box.min) +
                          glm::length(after * box.max - before * box.max);
    if (motion < 1e-6 * size) break;
  }
  result.median_distance_after = median;
  // Back to world: aligned(v) = S(v - centre) + centre.
  Similarity3d local = parameters.Current();
  result.aligned_from_mesh = local;
  result.aligned_from_mesh.translation =
      local.translation + center - local.scale * (local.rotation * center);
  return result;
}

}  // namespace vdtm
