#include "proxy/proxy_candidates.h"

#include <array>
#include <cmath>
#include <limits>
#include <tuple>

#include "core/numbers.h"
#include "proxy/proxy_geometry.h"
#include "proxy/proxy_points.h"

namespace vdtm {
namespace {

constexpr double kDegree = kPi / 180.0;

// The ground must have this share of the cameras above it (a few may stand on a lower terrace),
// and this share of the best level plane's support (a small low plane is a step, not the ground).
constexpr double kGroundCamerasAbove = 0.8;
constexpr double kGroundMinSupportShare = 0.3;
// A box face moves onto a wall's (or a roof's) least-squares offset when that lies within this
// fraction of the box's extent of the robust bound.
constexpr double kBoxFaceSnap = 0.1;
// A box thinner than this many inlier thresholds along any axis is a plane, not a box.
constexpr double kMinBoxThresholds = 4.0;
// Below this length the projected hint is too short to give a direction: use the inliers' own.
constexpr double kMinHintLength = 0.2;

// Robust bounds of weighted samples: the 1st and 99th percentiles, widened by the amount uniform
// samples would fall short of the true ends (each percentile sits 1/98 of their distance inside).
std::pair<double, double> RobustRange(const std::vector<double>& values, const std::vector<double>& weights) {
  const std::vector<double> q = WeightedQuantiles(values, weights, {0.01, 0.99});
  const double lo = q[0], hi = q[1];
  const double widen = (hi - lo) / 98.0;
  return {lo - widen, hi + widen};
}

glm::dvec3 ProjectOnto(const glm::dvec3& direction, const glm::dvec3& normal) {
  return direction - glm::dot(direction, normal) * normal;
}

bool IsVertical(const Plane& plane, const glm::dvec3& up, const ProxyOptions& options) {
  return std::abs(glm::dot(plane.normal, up)) < std::sin(options.vertical_tolerance_deg * kDegree);
}

// Level facing either way (the ground before it is turned up, rectangles' hints).
bool IsLevel(const Plane& plane, const glm::dvec3& up, const ProxyOptions& options) {
  return std::abs(glm::dot(plane.normal, up)) > std::cos(options.level_tolerance_deg * kDegree);
}

// The plane's height along up, whichever way it faces.
double HeightAlong(const Plane& plane, const glm::dvec3& up) {
  return glm::dot(plane.normal, up) > 0 ? plane.offset : -plane.offset;
}

// The inliers' principal direction within the plane.
glm::dvec3 PrincipalDirection(const glm::dvec3& n, const LocalPoints& points, const std::vector<uint32_t>& inliers) {
  glm::dmat3 scatter(0.0);
  glm::dvec3 mean(0.0);
  double total = 0.0;
  for (uint32_t i : inliers) {
    mean += points.weights[i] * points.positions[i];
    total += points.weights[i];
  }
  mean /= total;
  for (uint32_t i : inliers) {
    const glm::dvec3 d = ProjectOnto(points.positions[i] - mean, n);
    scatter += points.weights[i] * glm::outerProduct(d, d);
  }
  return ProjectOnto(EigenSymmetric3(scatter).eigenvectors[2], n);
}

// A rectangle in `plane` bounding the inliers, its v axis along `v_hint` projected into the plane
// (gravity for walls, the dominant wall direction for roofs and the ground), else along the
// inliers' principal direction.
Rectangle BoundRectangle(const Plane& plane, const glm::dvec3& v_hint, const LocalPoints& points,
                         const std::vector<uint32_t>& inliers) {
  const glm::dvec3 n = plane.normal;
  glm::dvec3 v = ProjectOnto(v_hint, n);
  if (glm::length(v) < kMinHintLength) v = PrincipalDirection(n, points, inliers);
  v = glm::normalize(v);
  const glm::dvec3 u = glm::cross(v, n);
  const glm::dvec3 origin = n * plane.offset;
  std::vector<double> s, t, w;
  for (uint32_t i : inliers) {
    s.push_back(glm::dot(points.positions[i] - origin, u));
    t.push_back(glm::dot(points.positions[i] - origin, v));
    w.push_back(points.weights[i]);
  }
  const auto [s_lo, s_hi] = RobustRange(s, w);
  const auto [t_lo, t_hi] = RobustRange(t, w);
  Rectangle rect;
  rect.u = u;
  rect.v = v;
  rect.center = origin + 0.5 * (s_lo + s_hi) * u + 0.5 * (t_lo + t_hi) * v;
  rect.half_size = {0.5 * (s_hi - s_lo), 0.5 * (t_hi - t_lo)};
  return rect;
}

// The box's frame and members: the walls within options.box_wall_tolerance_deg of the wall axis
// (modulo 90°) turn it by their support-weighted four-fold circular mean; the roofs face up.
struct BoxFrame {
  std::array<glm::dvec3, 3> axes;  // two horizontal, then up
  std::vector<int> walls, roofs;   // indices into the candidates
};

BoxFrame AlignBoxToWalls(const std::vector<ProxyPrimitive>& candidates, const glm::dvec3& up,
                         const glm::dvec3& wall_axis, const ProxyOptions& options) {
  BoxFrame frame;
  glm::dvec3 a = wall_axis, b = glm::cross(up, a);
  glm::dvec2 mean4(0.0);
  for (size_t j = 0; j < candidates.size(); ++j) {
    const ProxyPrimitive& c = candidates[j];
    if (c.kind == PrimitiveKind::kGround) continue;
    if (!IsVertical(c.plane, up, options)) {
      if (glm::dot(c.plane.normal, up) > std::cos(options.level_tolerance_deg * kDegree))
        frame.roofs.push_back(static_cast<int>(j));
      continue;
    }
    const glm::dvec3 h = glm::normalize(ProjectOnto(c.plane.normal, up));
    const double theta = std::atan2(glm::dot(h, b), glm::dot(h, a));
    const double folded = std::remainder(theta, kPi / 2.0);
    if (std::abs(folded) > options.box_wall_tolerance_deg * kDegree) continue;
    frame.walls.push_back(static_cast<int>(j));
    mean4 += c.support * glm::dvec2(std::cos(4.0 * theta), std::sin(4.0 * theta));
  }
  const double rotation = std::atan2(mean4.y, mean4.x) / 4.0;
  a = std::cos(rotation) * a + std::sin(rotation) * b;
  b = glm::cross(up, a);
  frame.axes = {a, b, up};
  return frame;
}

// The box's bounds along its axes: robust ranges of the members' inliers, lateral faces moved onto
// walls near them, the bottom on the ground, the top onto a roof near it. False without inliers.
bool BoxBounds(const LocalPoints& points, const std::vector<ProxyPrimitive>& candidates, const BoxFrame& frame,
               int ground, const ProxyOptions& options, glm::dvec3* lo, glm::dvec3* hi) {
  std::vector<int> members = frame.walls;
  members.insert(members.end(), frame.roofs.begin(), frame.roofs.end());
  std::array<std::vector<double>, 3> coords;
  std::vector<double> w;
  for (int j : members) {
    for (uint32_t i : candidates[j].inliers) {
      for (int k = 0; k < 3; ++k) coords[k].push_back(glm::dot(points.positions[i], frame.axes[k]));
      w.push_back(points.weights[i]);
    }
  }
  if (w.empty()) return false;
  for (int k = 0; k < 3; ++k) std::tie((*lo)[k], (*hi)[k]) = RobustRange(coords[k], w);
  // Lateral faces on the walls' least-squares offsets where a wall lies near the bound.
  for (int k = 0; k < 2; ++k) {
    const double extent = (*hi)[k] - (*lo)[k];
    double best_lo = kBoxFaceSnap * extent, best_hi = kBoxFaceSnap * extent;
    for (int j : frame.walls) {
      const Plane& p = candidates[j].plane;
      if (std::abs(glm::dot(p.normal, frame.axes[k])) < std::cos(options.box_face_tolerance_deg * kDegree)) continue;
      const double offset = glm::dot(p.normal, frame.axes[k]) > 0 ? p.offset : -p.offset;
      if (std::abs(offset - (*lo)[k]) < best_lo) best_lo = std::abs(offset - (*lo)[k]), (*lo)[k] = offset;
      if (std::abs(offset - (*hi)[k]) < best_hi) best_hi = std::abs(offset - (*hi)[k]), (*hi)[k] = offset;
    }
  }
  if (ground >= 0) (*lo)[2] = candidates[ground].plane.offset;
  for (int j : frame.roofs) {
    const double height = HeightAlong(candidates[j].plane, frame.axes[2]);
    if (std::abs(height - (*hi)[2]) < kBoxFaceSnap * ((*hi)[2] - (*lo)[2])) (*hi)[2] = height;
  }
  return true;
}

}  // namespace

void OrientTowardCameras(const LocalPoints& points, const std::vector<uint32_t>& inliers, Plane* plane) {
  double vote = 0.0;
  for (uint32_t i : inliers) vote += points.weights[i] * glm::dot(plane->normal, points.toward[i]);
  if (vote < 0.0) *plane = {-plane->normal, -plane->offset};
}

int FindGround(const std::vector<DetectedPlane>& detected, const glm::dvec3& up,
               const std::vector<glm::dvec3>& camera_centers, const ProxyOptions& options) {
  double best_support = 0.0;
  std::vector<int> horizontal;
  for (size_t j = 0; j < detected.size(); ++j) {
    Plane plane = detected[j].plane;
    if (!IsLevel(plane, up, options)) continue;
    if (glm::dot(plane.normal, up) < 0.0) plane = {-plane.normal, -plane.offset};
    size_t above = 0;
    for (const glm::dvec3& c : camera_centers) above += plane.SignedDistance(c) > 0.0;
    if (!camera_centers.empty() && above < kGroundCamerasAbove * camera_centers.size()) continue;
    horizontal.push_back(static_cast<int>(j));
    best_support = std::max(best_support, detected[j].support);
  }
  int ground = -1;
  double lowest = std::numeric_limits<double>::infinity();
  for (int j : horizontal) {
    if (detected[j].support < kGroundMinSupportShare * best_support) continue;
    const double height = HeightAlong(detected[j].plane, up);
    if (height < lowest) {
      lowest = height;
      ground = j;
    }
  }
  return ground;
}

void SnapVerticalAndLevel(const LocalPoints& points, int ground, const glm::dvec3& up,
                          const ProxyOptions& options, std::vector<DetectedPlane>* detected) {
  for (size_t j = 0; j < detected->size(); ++j) {
    if (static_cast<int>(j) == ground) continue;
    DetectedPlane& d = (*detected)[j];
    const double along_up = glm::dot(d.plane.normal, up);
    glm::dvec3 normal;
    if (std::abs(along_up) < std::sin(options.snap_tolerance_deg * kDegree)) {
      normal = glm::normalize(ProjectOnto(d.plane.normal, up));
    } else if (std::abs(along_up) > std::cos(options.snap_tolerance_deg * kDegree)) {
      normal = along_up > 0 ? up : -up;
    } else {
      continue;
    }
    double offset = 0.0, total = 0.0;
    for (uint32_t i : d.inliers) {
      offset += points.weights[i] * glm::dot(normal, points.positions[i]);
      total += points.weights[i];
    }
    if (total <= 0.0) continue;
    d.plane = {normal, offset / total};
  }
}

glm::dvec3 DominantWallAxis(const std::vector<DetectedPlane>& detected, const glm::dvec3& up,
                            const ProxyOptions& options) {
  for (const DetectedPlane& d : detected) {
    if (IsVertical(d.plane, up, options)) return glm::normalize(ProjectOnto(d.plane.normal, up));
  }
  return glm::dvec3(0.0);
}

std::vector<ProxyPrimitive> BoundedRectangles(const LocalPoints& points, const std::vector<DetectedPlane>& detected,
                                              int ground, const glm::dvec3& up, const glm::dvec3& wall_axis,
                                              const ProxyOptions& options) {
  std::vector<ProxyPrimitive> candidates;
  int plane_number = 0;
  for (size_t j = 0; j < detected.size(); ++j) {
    const DetectedPlane& d = detected[j];
    ProxyPrimitive c;
    const bool is_ground = static_cast<int>(j) == ground;
    c.kind = is_ground ? PrimitiveKind::kGround : PrimitiveKind::kPlane;
    c.name = is_ground ? "ground" : "plane " + std::to_string(++plane_number);
    c.plane = d.plane;
    const glm::dvec3 hint =
        IsLevel(d.plane, up, options) ? (glm::length(wall_axis) > 0 ? wall_axis : glm::dvec3(0.0)) : up;
    c.rect = BoundRectangle(d.plane, hint, points, d.inliers);
    c.inliers = d.inliers;
    c.support = d.support;
    c.rms = d.rms;
    candidates.push_back(std::move(c));
  }
  return candidates;
}

std::optional<ProxyPrimitive> FitOrientedBox(const LocalPoints& points, const std::vector<ProxyPrimitive>& candidates,
                                             int ground, const glm::dvec3& up, const glm::dvec3& wall_axis,
                                             double threshold, const ProxyOptions& options) {
  if (!(glm::length(wall_axis) > 0.0)) return std::nullopt;
  const BoxFrame frame = AlignBoxToWalls(candidates, up, wall_axis, options);
  glm::dvec3 lo, hi;
  if (frame.walls.size() < 2 || !BoxBounds(points, candidates, frame, ground, options, &lo, &hi)) return std::nullopt;
  const glm::dvec3 size = hi - lo;
  const double min_size = kMinBoxThresholds * threshold;
  if (!(size.x > min_size && size.y > min_size && size.z > min_size)) return std::nullopt;
  ProxyPrimitive box;
  box.kind = PrimitiveKind::kBox;
  box.name = "box";
  box.box.axes = frame.axes;
  box.box.half_size = 0.5 * size;
  box.box.center = glm::dvec3(0.0);
  for (int k = 0; k < 3; ++k) box.box.center += 0.5 * (lo[k] + hi[k]) * frame.axes[k];
  double rms = 0.0;
  for (uint32_t i = 0; i < points.positions.size(); ++i) {
    const double d = box.box.SurfaceDistance(points.positions[i]);
    if (d < threshold && points.weights[i] > 0.0) {
      box.inliers.push_back(i);
      box.support += points.weights[i];
      rms += points.weights[i] * d * d;
    }
  }
  if (!(box.support > 0.0)) return std::nullopt;
  box.rms = std::sqrt(rms / box.support);
  return box;
}

}  // namespace vdtm
