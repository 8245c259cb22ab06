// Dominant planes of a point cloud by sequential RANSAC (Fischler & Bolles 1981, "Random sample
// consensus") with locally drawn samples (Schnabel, Wahl, Klein 2007, "Efficient RANSAC for
// point-cloud shape detection": the second and third points come from the first one's
// neighbourhood, so a plane holding a few percent of the points is still found in hundreds of
// draws), each plane refined by weighted total least squares on its inliers.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "proxy/proxy_geometry.h"

namespace vdtm {

struct PlaneDetectionOptions {
  double threshold = 0.0;    // inlier distance, world units (> 0)
  double min_support = 0.0;  // stop when the best plane's weighted inlier count is below this
  int max_planes = 16;
  int iterations = 400;      // hypotheses per plane
  double locality = 0.0;     // neighbourhood for the 2nd and 3rd sample (cell size), world units
  uint64_t seed = 1;
  // Optional per-point unit normals (zero: unknown). A point whose normal is more than
  // max_normal_angle from the plane's is no inlier, so a slab through several walls is no plane.
  const std::vector<glm::dvec3>* normals = nullptr;
  double max_normal_angle_deg = 30.0;
  // > 0: a plane keeps only the largest connected patch of its inliers (cells of this size in the
  // plane, 8-connected; Schnabel et al. 2007 §4.4), so one plane does not span a pillar here and
  // a step there; the rest stay available to other planes.
  double connectivity_cell = 0.0;
};

struct DetectedPlane {
  Plane plane;
  std::vector<uint32_t> inliers;  // indices into the input; each point in at most one plane
  double support = 0.0;           // sum of the inliers' weights
  double rms = 0.0;               // RMS distance of the inliers to the refined plane
};

// Planes in decreasing order of support. VDTM_CHECKs threshold > 0 and equal input sizes.
std::vector<DetectedPlane> DetectPlanes(const std::vector<glm::dvec3>& positions,
                                        const std::vector<double>& weights,
                                        const PlaneDetectionOptions& options);

// Refits `plane` to the points of `candidates` that are its inliers under `options`, `rounds` times; returns
// the inliers of the last round (and their weighted count in *support).
std::vector<uint32_t> RefinePlane(const std::vector<glm::dvec3>& positions,
                                  const std::vector<double>& weights,
                                  const std::vector<uint32_t>& candidates,
                                  const PlaneDetectionOptions& options, int rounds, Plane* plane,
                                  double* support, double* rms);

// The inliers (indices into positions) forming the heaviest 8-connected patch of `cell`-sized
// squares in `plane`.
std::vector<uint32_t> LargestConnectedPatch(const std::vector<glm::dvec3>& positions,
                                            const std::vector<double>& weights,
                                            const std::vector<uint32_t>& inliers, const Plane& plane,
                                            double cell);

}  // namespace vdtm
