// Fitness of a source view for a surface point (thesis §6.3, Fig. 6.1; Debevec, Yu, Borshukov
// 1998). An unmodelled bump of height h at p, seen by source r, lands in the virtual view v at a
// pixel distance (f h / z_v) |u_r - (u_r . u_v) u_v| / |n . u_r|; the factor f h / z_v is common
// to all sources at one pixel, so the penalty is
//     D_r = |u_r - (u_r . u_v) u_v| / |n . u_r| = sin(angle(u_r, u_v)) / |cos(angle(u_r, n))|,
// zero when r looks along the virtual ray and large for oblique sources. The plain angle between
// the rays is the cheaper alternative the thesis mentions. Both penalties are dimensionless.
#pragma once

#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

namespace vdtm {

enum class FitnessMetric { kThesis, kAngle };

// `to_point_from_source` = p - c_r (any length), `virtual_ray` = unit (p - c_v), `normal` unit.
// Rays more than 90 degrees apart continue the sine monotonically (2 - sin), so the penalty
// keeps growing with the angle. sin is taken from the cross product: exact for tiny angles, so a
// source coinciding with the virtual camera scores ~1e-7, not the ~3e-4 that 1 - cos^2 leaves.
inline float FitnessPenalty(FitnessMetric metric, const glm::vec3& to_point_from_source,
                            const glm::vec3& virtual_ray, const glm::vec3& normal) {
  const glm::vec3& d = to_point_from_source;
  const float sin_len = glm::length(glm::cross(d, virtual_ray));  // |d| sin
  const float cos_len = glm::dot(d, virtual_ray);                 // |d| cos
  if (metric == FitnessMetric::kAngle) return std::atan2(sin_len, cos_len);
  const float numerator =
      cos_len >= 0.0f ? sin_len : 2.0f * std::sqrt(glm::dot(d, d)) - sin_len;
  const float n_dot = std::abs(glm::dot(normal, d));  // |d| |cos(angle(u_r, n))|
  return n_dot > 0.0f ? numerator / n_dot : INFINITY;
}

// Unstructured Lumigraph Rendering's blending weight (Buehler et al. 2001, §4): with `thresh`
// the (k+1)-th best penalty, w = (1 - D / thresh) / max(D, epsilon): it falls to 0 exactly as a
// view leaves the k best, so weights are continuous, and a coincident view (D = 0) dominates
// all others by 1/epsilon. The compositor counts the k+1 views by their feathers (SlotShare), so
// the threshold moves continuously as a view fades out at the edge of its support.
// ULR's threshold from the best penalty and the (k+1)-th: when the (k+1)-th is no worse than the
// best, all k+1 views are equally fit (e.g. the same photo registered twice) and the falloff
// would zero every weight, leaving a hole where photos see the surface; they then blend with
// equal falloff (+inf), the symmetric choice at a tie that no continuous weighting can break.
inline float UlrThreshold(float best_penalty, float next_penalty) {
  return next_penalty > best_penalty ? next_penalty : INFINITY;
}

// How much of one of the k+1 slots a view takes at a sample of feather f (frame edge, mask,
// silhouette): all of it from kFullSlotFeather up, falling linearly to none at 0. Continuous,
// and most of the feather ramp counts whole, so the blend there keeps to k views as ULR's does
// (counting f itself blended more views in the ramps: 0.04 dB less held-out PSNR).
inline constexpr float kFullSlotFeather = 0.5f;
inline float SlotShare(float feather) { return std::min(1.0f, feather / kFullSlotFeather); }

// ULR's threshold with views counted by their slot shares: walking the views by increasing
// penalty, the penalty where the shares reach `slots` (= k+1), interpolated within the view
// that completes the count (all shares 1: the (k+1)-th penalty); short of `slots` after the last
// view, (slots / total share) times its penalty, which meets the full case continuously and
// grows without bound as the views fade. `before` is the penalty of the view before the last
// (unused when the count falls short), `last` the last view's, `total` the shares up to and
// including it.
inline float SlotThreshold(float before, float last, float last_share, float total, float slots) {
  if (total >= slots) return before + (last - before) * (slots - (total - last_share)) / last_share;
  return last * slots / total;
}

inline float UlrWeight(float penalty, float thresh, float epsilon) {
  const float falloff = std::isinf(thresh) ? 1.0f : 1.0f - penalty / thresh;
  return falloff > 0.0f ? falloff / std::max(penalty, epsilon) : 0.0f;
}

}  // namespace vdtm
