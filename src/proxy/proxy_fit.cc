#include "proxy/proxy_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "core/error.h"
#include "core/format.h"
#include "core/stopwatch.h"
#include "proxy/plane_detection.h"
#include "proxy/proxy_join.h"
#include "proxy/proxy_mesh.h"

namespace vdtm {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

// The working frame: points re-centred on their weighted mean, so that geo-registered
// coordinates lose no precision in squared distances.
struct LocalPoints {
  std::vector<glm::dvec3> positions;
  std::vector<double> weights;
  std::vector<glm::dvec3> toward;
  double total_weight = 0.0;
};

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

// A rectangle in `plane` bounding the inliers, its v axis along `v_hint` projected into the plane
// (gravity for walls, the dominant wall direction for roofs and the ground), else along the
// inliers' principal direction.
Rectangle BoundRectangle(const Plane& plane, const glm::dvec3& v_hint, const LocalPoints& points,
                         const std::vector<uint32_t>& inliers) {
  const glm::dvec3 n = plane.normal;
  glm::dvec3 v = ProjectOnto(v_hint, n);
  if (glm::length(v) < 0.2) {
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
    v = EigenSymmetric3(scatter).eigenvectors[2];
    v = ProjectOnto(v, n);
  }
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

// Orients the plane so that its front faces the cameras that observed its inliers.
void OrientTowardCameras(const LocalPoints& points, const std::vector<uint32_t>& inliers, Plane* plane) {
  double vote = 0.0;
  for (uint32_t i : inliers) vote += points.weights[i] * glm::dot(plane->normal, points.toward[i]);
  if (vote < 0.0) *plane = {-plane->normal, -plane->offset};
}

}  // namespace

bool ProxyOptions::Validate(std::string* why) const {
  auto fail = [&](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!(detail > 0.0 && detail < 0.5)) return fail("detail must be in (0, 0.5)");
  if (!(inlier_sigmas >= 1.0 && inlier_sigmas <= 10.0)) return fail("inlier_sigmas must be in [1, 10]");
  if (max_planes < 1 || max_planes > 64) return fail("max_planes must be in [1, 64]");
  if (!(min_support > 0.0 && min_support < 0.5)) return fail("min_support must be in (0, 0.5)");
  if (!(ground_margin >= 0.0 && ground_margin <= 10.0)) return fail("ground_margin must be in [0, 10]");
  if (!(snap_gap >= 0.0 && snap_gap <= 1.0)) return fail("snap_gap must be in [0, 1]");
  if (!(cell_size > 1e-4 && cell_size <= 1.0)) return fail("cell_size must be in (1e-4, 1]");
  if (max_points_for_selection < 100) return fail("max_points_for_selection must be at least 100");
  return true;
}

ProxyFit FitProxy(const ProxyInput& input, const ProxyOptions& options) {
  std::string why;
  VDTM_CHECK_MSG(options.Validate(&why), why);
  const Stopwatch total;
  ProxyFit fit;
  Stopwatch stage;
  auto end_stage = [&](const char* name) { fit.stage_seconds.emplace_back(name, stage.Lap()); };
  fit.scale = MeasureProxyScale(input, options.seed);
  const ProxyScale& scale = fit.scale;
  end_stage("scale");
  fit.sigma = std::max(scale.noise, options.detail * scale.size);
  fit.threshold = options.inlier_sigmas * fit.sigma;

  LocalPoints points;
  for (const ProxyPoint& p : input.points) {
    points.positions.push_back(p.position - scale.center);
    points.weights.push_back(std::max(p.weight, 0.0));
    points.toward.push_back(p.toward_cameras);
    points.total_weight += std::max(p.weight, 0.0);
  }
  std::vector<glm::dvec3> camera_centers;
  for (const ProxyCamera& c : input.cameras) camera_centers.push_back(c.center - scale.center);

  // Up: the cameras' mean up when they agree (people hold cameras level, COLMAP's y is down),
  // later replaced by the ground's normal; nothing assumes a world axis.
  glm::dvec3 up = scale.camera_up;
  fit.up_source = "cameras";
  if (scale.camera_up_agreement < 0.3) {
    up = scale.axes[2];
    fit.up_source = "principal axis";
    fit.warnings.push_back("the cameras' up directions disagree; taking the points' flattest axis as up");
  }

  // 2. Candidate planes.
  PlaneDetectionOptions detection;
  detection.threshold = fit.threshold;
  detection.min_support = std::max(options.min_support * points.total_weight, 3.0);
  detection.max_planes = options.max_planes;
  detection.locality = scale.size / 8.0;
  detection.seed = options.seed;
  const std::vector<glm::dvec3> normals = EstimateNormals(
      points.positions, scale.size * std::sqrt(4.0 / static_cast<double>(points.positions.size())), 10);
  detection.normals = &normals;
  end_stage("normals");
  // Patches are connected at a few point spacings (sparse points cluster on texture, so gaps of
  // a couple of spacings are normal), never finer than the inlier slab.
  detection.connectivity_cell = std::max(4.0 * scale.spacing, 2.0 * fit.threshold);
  std::vector<DetectedPlane> detected = DetectPlanes(points.positions, points.weights, detection);
  for (DetectedPlane& d : detected) OrientTowardCameras(points, d.inliers, &d.plane);
  end_stage("planes");

  // 3a. The ground: a plane horizontal with respect to up (within 25°) with the cameras above it,
  // well supported, and the lowest such.
  int ground = -1;
  if (options.allow_ground) {
    double best_support = 0.0;
    std::vector<int> horizontal;
    for (size_t j = 0; j < detected.size(); ++j) {
      Plane plane = detected[j].plane;
      if (std::abs(glm::dot(plane.normal, up)) < std::cos(25.0 * kDegree)) continue;
      if (glm::dot(plane.normal, up) < 0.0) plane = {-plane.normal, -plane.offset};
      size_t above = 0;
      for (const glm::dvec3& c : camera_centers) above += plane.SignedDistance(c) > 0.0;
      if (!camera_centers.empty() && above < 0.8 * camera_centers.size()) continue;
      horizontal.push_back(static_cast<int>(j));
      best_support = std::max(best_support, detected[j].support);
    }
    double lowest = std::numeric_limits<double>::infinity();
    for (int j : horizontal) {
      if (detected[j].support < 0.3 * best_support) continue;
      const double height = glm::dot(detected[j].plane.normal, up) > 0 ? detected[j].plane.offset
                                                                        : -detected[j].plane.offset;
      if (height < lowest) {
        lowest = height;
        ground = j;
      }
    }
    if (ground >= 0) {
      Plane& plane = detected[ground].plane;
      if (glm::dot(plane.normal, up) < 0.0) plane = {-plane.normal, -plane.offset};
      up = plane.normal;
      fit.up_source = "ground";
    }
  }
  fit.up = up;

  // Façade's constraints (Debevec 1996 §5.1: blocks have vertical walls and level roofs): with a
  // ground to define up, a plane within 5° of vertical or level is made exactly so, its offset the
  // weighted mean over its inliers. Relief (sills, cornices) and few points otherwise tilt walls.
  if (ground >= 0) {
    for (size_t j = 0; j < detected.size(); ++j) {
      if (static_cast<int>(j) == ground) continue;
      DetectedPlane& d = detected[j];
      const double along_up = glm::dot(d.plane.normal, up);
      glm::dvec3 normal;
      if (std::abs(along_up) < std::sin(5.0 * kDegree)) {
        normal = glm::normalize(ProjectOnto(d.plane.normal, up));
      } else if (std::abs(along_up) > std::cos(5.0 * kDegree)) {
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

  // The dominant wall direction: horizontal normal of the best-supported vertical plane.
  auto is_vertical = [&](const Plane& p) { return std::abs(glm::dot(p.normal, up)) < std::sin(15.0 * kDegree); };
  glm::dvec3 wall_axis(0.0);
  for (const DetectedPlane& d : detected) {
    if (is_vertical(d.plane)) {
      wall_axis = glm::normalize(ProjectOnto(d.plane.normal, up));
      break;  // detected planes are sorted by support
    }
  }

  // 3b. Bounded rectangles.
  int plane_number = 0;
  for (size_t j = 0; j < detected.size(); ++j) {
    const DetectedPlane& d = detected[j];
    ProxyPrimitive c;
    const bool is_ground = static_cast<int>(j) == ground;
    c.kind = is_ground ? PrimitiveKind::kGround : PrimitiveKind::kPlane;
    c.name = is_ground ? "ground" : "plane " + std::to_string(++plane_number);
    c.plane = d.plane;
    const bool horizontal = std::abs(glm::dot(d.plane.normal, up)) > std::cos(25.0 * kDegree);
    const glm::dvec3 hint = horizontal ? (glm::length(wall_axis) > 0 ? wall_axis : glm::dvec3(0.0)) : up;
    c.rect = BoundRectangle(d.plane, hint, points, d.inliers);
    c.inliers = d.inliers;
    c.support = d.support;
    c.rms = d.rms;
    fit.candidates.push_back(std::move(c));
  }

  // 3c. An oriented box on the walls aligned with the dominant direction (and the roofs).
  int box_index = -1;
  if (options.allow_box && glm::length(wall_axis) > 0.0) {
    glm::dvec3 a = wall_axis, b = glm::cross(up, a);
    // Four-fold circular mean of the aligned walls' directions.
    glm::dvec2 mean4(0.0);
    std::vector<int> walls, roofs;
    for (size_t j = 0; j < fit.candidates.size(); ++j) {
      const ProxyPrimitive& c = fit.candidates[j];
      if (c.kind == PrimitiveKind::kGround) continue;
      if (!is_vertical(c.plane)) {
        if (glm::dot(c.plane.normal, up) > std::cos(25.0 * kDegree)) roofs.push_back(static_cast<int>(j));
        continue;
      }
      const glm::dvec3 h = glm::normalize(ProjectOnto(c.plane.normal, up));
      const double theta = std::atan2(glm::dot(h, b), glm::dot(h, a));
      const double folded = std::remainder(theta, std::numbers::pi / 2.0);
      if (std::abs(folded) > 12.0 * kDegree) continue;
      walls.push_back(static_cast<int>(j));
      mean4 += c.support * glm::dvec2(std::cos(4.0 * theta), std::sin(4.0 * theta));
    }
    const double rotation = std::atan2(mean4.y, mean4.x) / 4.0;
    a = std::cos(rotation) * a + std::sin(rotation) * b;
    b = glm::cross(up, a);
    const std::array<glm::dvec3, 3> axes{a, b, up};
    std::vector<int> members = walls;
    members.insert(members.end(), roofs.begin(), roofs.end());
    std::array<std::vector<double>, 3> coords;
    std::vector<double> w;
    for (int j : members) {
      for (uint32_t i : fit.candidates[j].inliers) {
        for (int k = 0; k < 3; ++k) coords[k].push_back(glm::dot(points.positions[i], axes[k]));
        w.push_back(points.weights[i]);
      }
    }
    if (walls.size() >= 2 && !w.empty()) {
      glm::dvec3 lo, hi;
      for (int k = 0; k < 3; ++k) std::tie(lo[k], hi[k]) = RobustRange(coords[k], w);
      // Lateral faces on the walls' least-squares offsets where a wall lies near the bound.
      for (int k = 0; k < 2; ++k) {
        const double extent = hi[k] - lo[k];
        double best_lo = 0.1 * extent, best_hi = 0.1 * extent;
        for (int j : walls) {
          const Plane& p = fit.candidates[j].plane;
          if (std::abs(glm::dot(p.normal, axes[k])) < std::cos(15.0 * kDegree)) continue;
          const double offset = glm::dot(p.normal, axes[k]) > 0 ? p.offset : -p.offset;
          if (std::abs(offset - lo[k]) < best_lo) best_lo = std::abs(offset - lo[k]), lo[k] = offset;
          if (std::abs(offset - hi[k]) < best_hi) best_hi = std::abs(offset - hi[k]), hi[k] = offset;
        }
      }
      if (ground >= 0) lo[2] = fit.candidates[ground].plane.offset;
      for (int j : roofs) {
        const Plane& p = fit.candidates[j].plane;
        const double height = glm::dot(p.normal, up) > 0 ? p.offset : -p.offset;
        if (std::abs(height - hi[2]) < 0.1 * (hi[2] - lo[2])) hi[2] = height;
      }
      const glm::dvec3 size = hi - lo;
      if (size.x > 4.0 * fit.threshold && size.y > 4.0 * fit.threshold && size.z > 4.0 * fit.threshold) {
        ProxyPrimitive box;
        box.kind = PrimitiveKind::kBox;
        box.name = "box";
        box.box.axes = axes;
        box.box.half_size = 0.5 * size;
        box.box.center = glm::dvec3(0.0);
        for (int k = 0; k < 3; ++k) box.box.center += 0.5 * (lo[k] + hi[k]) * axes[k];
        double rms = 0.0;
        for (uint32_t i = 0; i < points.positions.size(); ++i) {
          const double d = box.box.SurfaceDistance(points.positions[i]);
          if (d < fit.threshold && points.weights[i] > 0.0) {
            box.inliers.push_back(i);
            box.support += points.weights[i];
            rms += points.weights[i] * d * d;
          }
        }
        if (box.support > 0.0) {
          box.rms = std::sqrt(rms / box.support);
          box_index = static_cast<int>(fit.candidates.size());
          fit.candidates.push_back(std::move(box));
        }
      }
    }
  }

  end_stage("primitives");
  // 4. Model selection on a seeded subset.
  std::vector<glm::dvec3> subset;
  std::vector<double> subset_weights;
  {
    const size_t n = points.positions.size();
    const size_t m = std::min<size_t>(n, options.max_points_for_selection);
    uint64_t state = options.seed ^ 0xD1B54A32D192ED03ull;
    for (size_t k = 0; k < m; ++k) {
      size_t i = k;
      if (m < n) {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        i = (state >> 11) % n;
      }
      if (points.weights[i] <= 0.0) continue;
      subset.push_back(points.positions[i]);
      subset_weights.push_back(points.weights[i]);
    }
  }
  // The background spreads outliers over the points' robust box (no axis thinner than 10 σ).
  double volume = 1.0;
  for (int k = 0; k < 3; ++k) volume *= std::max(scale.extent[k], 10.0 * fit.sigma);
  const ModelSelector selector(subset, subset_weights, points.total_weight, fit.candidates, fit.sigma, volume);
  std::vector<int> plane_pool;
  for (size_t j = 0; j < fit.candidates.size(); ++j)
    if (fit.candidates[j].kind != PrimitiveKind::kBox) plane_pool.push_back(static_cast<int>(j));
  int refused = -1;
  double refused_delta = selector.GreedyForward("planes", plane_pool, {}, &fit.models, &refused);
  auto describe_refusal = [&](const std::string& family, int j, double delta) {
    if (j < 0) return;
    fit.refusals.push_back(family + ": adding " + fit.candidates[j].name + " (" +
                           std::to_string(fit.candidates[j].inliers.size()) + " points) would raise BIC by " +
                           Format("%+.1f", delta));
  };
  describe_refusal("planes", refused, refused_delta);
  if (box_index >= 0) {
    // Planes the box already explains (most of their weight on its surface) would only duplicate it.
    std::vector<int> box_pool{box_index};
    const ProxyPrimitive& box = fit.candidates[box_index];
    for (int j : plane_pool) {
      double on_box = 0.0;
      for (uint32_t i : fit.candidates[j].inliers)
        if (box.box.SurfaceDistance(points.positions[i]) < fit.threshold) on_box += points.weights[i];
      if (on_box < 0.5 * fit.candidates[j].support) box_pool.push_back(j);
    }
    refused_delta = selector.GreedyForward("box", box_pool, {box_index}, &fit.models, &refused);
    describe_refusal("box", refused, refused_delta);
  }
  for (size_t k = 0; k < fit.models.size(); ++k) {
    if (fit.winner < 0 || fit.models[k].bic < fit.models[fit.winner].bic) fit.winner = static_cast<int>(k);
  }
  const ModelScore& best = fit.models[fit.winner];
  if (best.members.empty()) {
    fit.winner = -1;
    fit.reason = "no primitive explains the points better than the outlier background";
  } else {
    // The runner-up: the best model that is not the winner.
    int runner_up = -1;
    for (size_t k = 0; k < fit.models.size(); ++k) {
      if (static_cast<int>(k) == fit.winner) continue;
      if (runner_up < 0 || fit.models[k].bic < fit.models[runner_up].bic) runner_up = static_cast<int>(k);
    }
    fit.reason = "'" + ModelLabel(best, fit.candidates) + "' has the lowest BIC (" + Format("%.1f", best.bic) + ")";
    if (runner_up >= 0) {
      fit.reason += "; runner-up '" + ModelLabel(fit.models[runner_up], fit.candidates) + "' (" +
                    fit.models[runner_up].family + ") is worse by " +
                    Format("%.1f", fit.models[runner_up].bic - best.bic);
    }
  }

  end_stage("selection");
  // 5 and 6. Join and mesh the winner, then return to world coordinates.
  if (fit.winner >= 0) {
    for (int j : best.members) fit.primitives.push_back(fit.candidates[j]);
    JoinOptions join;
    join.up = up;
    join.gap_fraction = options.snap_gap;
    join.min_gap = 3.0 * fit.threshold;
    join.ground_margin = options.ground_margin * scale.size;
    JoinPrimitives(join, camera_centers, &fit.primitives);
    fit.mesh = MeshPrimitives(fit.primitives, options.cell_size * scale.size);
    for (glm::dvec3& v : fit.mesh.vertices) v += scale.center;
  }
  auto to_world = [&](ProxyPrimitive& c) {
    c.plane.offset += glm::dot(c.plane.normal, scale.center);
    c.rect.center += scale.center;
    c.box.center += scale.center;
  };
  for (ProxyPrimitive& c : fit.candidates) to_world(c);
  for (ProxyPrimitive& c : fit.primitives) to_world(c);
  end_stage("join+mesh");
  fit.seconds = total.Seconds();
  return fit;
}

}  // namespace vdtm
