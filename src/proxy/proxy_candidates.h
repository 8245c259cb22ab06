// Stage 3 of FitProxy (proxy_fit.h): from the detected planes to candidate primitives, all in the
// working frame (the points re-centred on ProxyScale::center): the ground, Façade's vertical walls
// and level roofs (Debevec, Taylor, Malik 1996 §5.1), bounded rectangles and an oriented box.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "proxy/plane_detection.h"
#include "proxy/primitive.h"
#include "proxy/proxy_fit.h"

namespace vdtm {

// The working frame: points re-centred on their weighted mean, so that geo-registered
// coordinates lose no precision in squared distances.
struct LocalPoints {
  std::vector<glm::dvec3> positions;
  std::vector<double> weights;  // clamped at 0
  std::vector<glm::dvec3> toward;
  double total_weight = 0.0;
};

// Orients the plane so that its front faces the cameras that observed its inliers.
void OrientTowardCameras(const LocalPoints& points, const std::vector<uint32_t>& inliers, Plane* plane);

// The ground: among the planes level within options.level_tolerance_deg with most cameras above
// them, and supported by a good share of the best such plane, the lowest. -1 when there is none.
// `up` is a unit vector; the result's plane may still face down.
int FindGround(const std::vector<DetectedPlane>& detected, const glm::dvec3& up,
               const std::vector<glm::dvec3>& camera_centers, const ProxyOptions& options);

// With a ground to define up: every other plane within options.snap_tolerance_deg of vertical or
// level is made exactly so, its offset the weighted mean over its inliers. Relief (sills, cornices)
// and few points otherwise tilt walls.
void SnapVerticalAndLevel(const LocalPoints& points, int ground, const glm::dvec3& up,
                          const ProxyOptions& options, std::vector<DetectedPlane>* detected);

// The dominant wall direction: the horizontal normal of the best-supported vertical plane
// (`detected` is sorted by support); zero when no plane is vertical.
glm::dvec3 DominantWallAxis(const std::vector<DetectedPlane>& detected, const glm::dvec3& up,
                            const ProxyOptions& options);

// One bounded rectangle per detected plane ("ground", "plane 1", ...): walls keep up as their
// v axis, level planes the wall axis.
std::vector<ProxyPrimitive> BoundedRectangles(const LocalPoints& points, const std::vector<DetectedPlane>& detected,
                                              int ground, const glm::dvec3& up, const glm::dvec3& wall_axis,
                                              const ProxyOptions& options);

// An oriented box on the walls aligned with the wall axis, its top on a roof near its bound and its
// bottom on the ground; nullopt when fewer than two walls align, when the box is thinner than a few
// inlier thresholds, or when no point lies on it. `threshold` is the inlier distance, world units.
std::optional<ProxyPrimitive> FitOrientedBox(const LocalPoints& points, const std::vector<ProxyPrimitive>& candidates,
                                             int ground, const glm::dvec3& up, const glm::dvec3& wall_axis,
                                             double threshold, const ProxyOptions& options);

}  // namespace vdtm
