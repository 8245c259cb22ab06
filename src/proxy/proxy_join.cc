#include "proxy/proxy_join.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace vdtm {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// Grows the ground rectangle (in its own axes) over `targets`, plus a margin.
void ExtendGround(const std::vector<glm::dvec3>& targets, double margin, Rectangle* ground) {
  const glm::dvec3 u = ground->u, v = ground->v;
  double s_lo = -ground->half_size.x, s_hi = ground->half_size.x;
  double t_lo = -ground->half_size.y, t_hi = ground->half_size.y;
  for (const glm::dvec3& p : targets) {
    const double s = glm::dot(p - ground->center, u), t = glm::dot(p - ground->center, v);
    s_lo = std::min(s_lo, s - margin);
    s_hi = std::max(s_hi, s + margin);
    t_lo = std::min(t_lo, t - margin);
    t_hi = std::max(t_hi, t + margin);
  }
  ground->center += 0.5 * (s_lo + s_hi) * u + 0.5 * (t_lo + t_hi) * v;
  ground->half_size = {0.5 * (s_hi - s_lo), 0.5 * (t_hi - t_lo)};
}

}  // namespace

bool SnapEdgeToPlane(const Plane& plane, double gap, bool extend_only,
                     const std::function<bool(const glm::dvec3&)>& reaches, Rectangle* rect) {
  if (std::abs(glm::dot(plane.normal, rect->Normal())) > std::cos(30.0 * kDegree)) return false;
  // In the rectangle's coordinates (s along u, t along v) the intersection line is
  // alpha s + beta t = gamma.
  const double alpha = glm::dot(plane.normal, rect->u);
  const double beta = glm::dot(plane.normal, rect->v);
  const double gamma = plane.offset - glm::dot(plane.normal, rect->center);
  const double norm = std::hypot(alpha, beta);
  if (norm <= 0.0) return false;
  const double parallel = std::sin(10.0 * kDegree) * norm;
  // The line runs along u (|alpha| small): a t = const edge; along v: an s = const edge.
  for (int axis = 0; axis < 2; ++axis) {
    const double across = axis == 0 ? beta : alpha;  // coefficient of the coordinate being moved
    const double along = axis == 0 ? alpha : beta;
    if (std::abs(along) > parallel) continue;
    const double line = gamma / across;  // the coordinate of the line at the centre
    const double half = axis == 0 ? rect->half_size.y : rect->half_size.x;
    const double beyond = std::abs(line) - half;  // > 0: the line lies outside the rectangle
    if (beyond > gap || beyond < (extend_only ? 0.0 : -gap) || std::abs(beyond) < 1e-12 * (half + 1.0))
      continue;
    const glm::dvec3 direction = axis == 0 ? rect->v : rect->u;
    if (!reaches(rect->center + line * direction)) continue;
    const double lo = line > 0 ? -half : line, hi = line > 0 ? line : half;
    if (hi - lo <= 0.0) continue;
    rect->center += 0.5 * (lo + hi) * direction;
    if (axis == 0) rect->half_size.y = 0.5 * (hi - lo);
    else rect->half_size.x = 0.5 * (hi - lo);
    return true;
  }
  return false;
}

void JoinPrimitives(const JoinOptions& options, const std::vector<glm::dvec3>& camera_centers,
                    std::vector<ProxyPrimitive>* primitives) {
  std::vector<ProxyPrimitive>& prims = *primitives;
  // The ground first: under the cameras and every other primitive.
  for (ProxyPrimitive& g : prims) {
    if (g.kind != PrimitiveKind::kGround) continue;
    std::vector<glm::dvec3> targets = camera_centers;
    for (const ProxyPrimitive& other : prims) {
      if (&other == &g) continue;
      for (const Rectangle& r : other.Surfaces())
        for (const glm::dvec3& corner : r.Corners()) targets.push_back(corner);
    }
    ExtendGround(targets, options.ground_margin, &g.rect);
  }
  // Then each plane's edges against every other surface (strongest planes first: they are listed
  // in the order model selection chose them).
  for (size_t a = 0; a < prims.size(); ++a) {
    if (prims[a].kind != PrimitiveKind::kPlane) continue;
    for (size_t b = 0; b < prims.size(); ++b) {
      if (a == b) continue;
      const ProxyPrimitive& other = prims[b];
      for (const Rectangle& surface : other.Surfaces()) {
        Rectangle& rect = prims[a].rect;
        const double size = 2.0 * std::max(rect.half_size.x, rect.half_size.y);
        const double gap = std::max(options.min_gap, options.gap_fraction * size);
        const Plane plane{surface.Normal(), glm::dot(surface.Normal(), surface.center)};
        if (other.kind == PrimitiveKind::kGround) {
          // Walls stand on the ground however far above it their lowest points were seen.
          const bool wall = std::abs(glm::dot(rect.Normal(), options.up)) < std::sin(30.0 * kDegree);
          if (!wall) continue;
          SnapEdgeToPlane(plane, std::numeric_limits<double>::infinity(), true,
                          [](const glm::dvec3&) { return true; }, &rect);
          continue;
        }
        // Convex corners only: the other surface must lie behind this one. Where it stands in
        // front (an annex against a long wall, a T-junction) the long wall runs on past it.
        if (glm::dot(rect.Normal(), surface.center - rect.center) >= 0.0) continue;
        SnapEdgeToPlane(plane, gap, false,
                        [&](const glm::dvec3& q) { return surface.Distance(q) < gap; }, &rect);
      }
    }
  }
}

}  // namespace vdtm
