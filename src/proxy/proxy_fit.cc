#include "proxy/proxy_fit.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/error.h"
#include "core/format.h"
#include "core/lcg.h"
#include "core/stopwatch.h"
#include "proxy/plane_detection.h"
#include "proxy/proxy_candidates.h"
#include "proxy/proxy_join.h"
#include "proxy/proxy_mesh.h"

namespace vdtm {
namespace {

// Below this agreement of the cameras' up vectors (|mean of unit vectors|) they are not held level.
constexpr double kMinCameraUpAgreement = 0.3;
// A plane the box already explains (this share of its weight on the box's surface) would only
// duplicate it in the box family.
constexpr double kOnBoxShare = 0.5;

LocalPoints ToLocalPoints(const ProxyInput& input, const glm::dvec3& center) {
  LocalPoints points;
  for (const ProxyPoint& p : input.points) {
    points.positions.push_back(p.position - center);
    points.weights.push_back(std::max(p.weight, 0.0));
    points.toward.push_back(p.toward_cameras);
    points.total_weight += std::max(p.weight, 0.0);
  }
  return points;
}

// Up before the ground is known: the cameras' mean up when they agree (people hold cameras level,
// COLMAP's y is down), else the points' flattest axis; nothing assumes a world axis.
glm::dvec3 InitialUp(const ProxyScale& scale, ProxyFit* fit) {
  fit->up_source = "cameras";
  if (scale.camera_up_agreement >= kMinCameraUpAgreement) return scale.camera_up;
  fit->up_source = "principal axis";
  fit->warnings.push_back("the cameras' up directions disagree; taking the points' flattest axis as up");
  return scale.axes[2];
}

// Stage 2: candidate planes by RANSAC, with point normals from 10 neighbours, each facing the
// cameras that saw its inliers. `end_stage` times the normals apart from the planes.
template <typename EndStage>
std::vector<DetectedPlane> DetectCandidatePlanes(const LocalPoints& points, const ProxyScale& scale,
                                                 const ProxyFit& fit, const ProxyOptions& options,
                                                 EndStage&& end_stage) {
  PlaneDetectionOptions detection;
  detection.threshold = fit.threshold;
  detection.min_support = std::max(options.min_support * points.total_weight, 3.0);
  detection.max_planes = options.max_planes;
  detection.locality = scale.size / 8.0;
  detection.seed = options.seed;
  // Normals from cells holding a few points each, on surfaces of area ~ size^2.
  const std::vector<glm::dvec3> normals = EstimateNormals(
      points.positions, scale.size * std::sqrt(4.0 / static_cast<double>(points.positions.size())), 10);
  detection.normals = &normals;
  end_stage("normals");
  // Patches are connected at a few point spacings (sparse points cluster on texture, so gaps of
  // a couple of spacings are normal), never finer than the inlier slab.
  detection.connectivity_cell = std::max(4.0 * scale.spacing, 2.0 * fit.threshold);
  std::vector<DetectedPlane> detected = DetectPlanes(points.positions, points.weights, detection);
  for (DetectedPlane& d : detected) OrientTowardCameras(points, d.inliers, &d.plane);
  return detected;
}

// Stage 3 (proxy_candidates.h): the ground (which then defines up), Façade's constraints, the
// rectangles and the box. Returns the box's index in fit->candidates, -1 without one.
int FitCandidates(const LocalPoints& points, const std::vector<glm::dvec3>& camera_centers,
                  const ProxyOptions& options, std::vector<DetectedPlane> detected, glm::dvec3 up, ProxyFit* fit) {
  int ground = -1;
  if (options.allow_ground) {
    ground = FindGround(detected, up, camera_centers, options);
    if (ground >= 0) {
      Plane& plane = detected[ground].plane;
      if (glm::dot(plane.normal, up) < 0.0) plane = {-plane.normal, -plane.offset};
      up = plane.normal;
      fit->up_source = "ground";
    }
  }
  fit->up = up;
  if (ground >= 0) SnapVerticalAndLevel(points, ground, up, options, &detected);
  const glm::dvec3 wall_axis = DominantWallAxis(detected, up, options);
  fit->candidates = BoundedRectangles(points, detected, ground, up, wall_axis, options);
  if (!options.allow_box) return -1;
  std::optional<ProxyPrimitive> box =
      FitOrientedBox(points, fit->candidates, ground, up, wall_axis, fit->threshold, options);
  if (!box) return -1;
  fit->candidates.push_back(std::move(*box));
  return static_cast<int>(fit->candidates.size()) - 1;
}

// The points model selection scores: all of them, or a seeded subset of at most
// options.max_points_for_selection (drawn with replacement); weightless points left out.
void SelectionSubset(const LocalPoints& points, const ProxyOptions& options, std::vector<glm::dvec3>* subset,
                     std::vector<double>* subset_weights) {
  const size_t n = points.positions.size();
  const size_t m = std::min<size_t>(n, options.max_points_for_selection);
  Lcg64 random(options.seed ^ 0xD1B54A32D192ED03ull);
  for (size_t k = 0; k < m; ++k) {
    const size_t i = m < n ? (random.Next() >> 11) % n : k;
    if (points.weights[i] <= 0.0) continue;
    subset->push_back(points.positions[i]);
    subset_weights->push_back(points.weights[i]);
  }
}

void DescribeRefusal(const std::string& family, int j, double delta, ProxyFit* fit) {
  if (j < 0) return;
  fit->refusals.push_back(family + ": adding " + fit->candidates[j].name + " (" +
                          std::to_string(fit->candidates[j].inliers.size()) + " points) would raise BIC by " +
                          Format("%+.1f", delta));
}

// The winner (lowest BIC) and why it won, in words; winner -1 when the empty model wins.
void ChooseWinner(ProxyFit* fit) {
  for (size_t k = 0; k < fit->models.size(); ++k) {
    if (fit->winner < 0 || fit->models[k].bic < fit->models[fit->winner].bic) fit->winner = static_cast<int>(k);
  }
  const ModelScore& best = fit->models[fit->winner];
  if (best.members.empty()) {
    fit->winner = -1;
    fit->reason = "no primitive explains the points better than the outlier background";
    return;
  }
  // The runner-up: the best model that is not the winner.
  int runner_up = -1;
  for (size_t k = 0; k < fit->models.size(); ++k) {
    if (static_cast<int>(k) == fit->winner) continue;
    if (runner_up < 0 || fit->models[k].bic < fit->models[runner_up].bic) runner_up = static_cast<int>(k);
  }
  fit->reason = "'" + ModelLabel(best, fit->candidates) + "' has the lowest BIC (" + Format("%.1f", best.bic) + ")";
  if (runner_up >= 0) {
    fit->reason += "; runner-up '" + ModelLabel(fit->models[runner_up], fit->candidates) + "' (" +
                   fit->models[runner_up].family + ") is worse by " +
                   Format("%.1f", fit->models[runner_up].bic - best.bic);
  }
}

// Stage 4 (model_selection.h): greedy forward selection over the planes, then over the box with
// the planes it does not already explain; the lowest BIC wins.
void SelectModel(const LocalPoints& points, const ProxyScale& scale, const ProxyOptions& options, int box_index,
                 ProxyFit* fit) {
  std::vector<glm::dvec3> subset;
  std::vector<double> subset_weights;
  SelectionSubset(points, options, &subset, &subset_weights);
  // The background spreads outliers over the points' robust box (no axis thinner than 10 σ).
  double volume = 1.0;
  for (int k = 0; k < 3; ++k) volume *= std::max(scale.extent[k], 10.0 * fit->sigma);
  const ModelSelector selector(subset, subset_weights, points.total_weight, fit->candidates, fit->sigma, volume);
  std::vector<int> plane_pool;
  for (size_t j = 0; j < fit->candidates.size(); ++j)
    if (fit->candidates[j].kind != PrimitiveKind::kBox) plane_pool.push_back(static_cast<int>(j));
  int refused = -1;
  double refused_delta = selector.GreedyForward("planes", plane_pool, {}, &fit->models, &refused);
  DescribeRefusal("planes", refused, refused_delta, fit);
  if (box_index >= 0) {
    std::vector<int> box_pool{box_index};
    const ProxyPrimitive& box = fit->candidates[box_index];
    for (int j : plane_pool) {
      double on_box = 0.0;
      for (uint32_t i : fit->candidates[j].inliers)
        if (box.box.SurfaceDistance(points.positions[i]) < fit->threshold) on_box += points.weights[i];
      if (on_box < kOnBoxShare * fit->candidates[j].support) box_pool.push_back(j);
    }
    refused_delta = selector.GreedyForward("box", box_pool, {box_index}, &fit->models, &refused);
    DescribeRefusal("box", refused, refused_delta, fit);
  }
  ChooseWinner(fit);
}

// Stages 5 and 6 (proxy_join.h, proxy_mesh.h): the winner's members joined and meshed; then every
// primitive and the mesh back in world coordinates.
void JoinAndMesh(const ProxyScale& scale, const std::vector<glm::dvec3>& camera_centers,
                 const ProxyOptions& options, ProxyFit* fit) {
  if (fit->winner >= 0) {
    for (int j : fit->models[fit->winner].members) fit->primitives.push_back(fit->candidates[j]);
    JoinOptions join;
    join.up = fit->up;
    join.gap_fraction = options.snap_gap;
    join.min_gap = 3.0 * fit->threshold;  // gaps within the inlier slab always close
    join.ground_margin = options.ground_margin * scale.size;
    JoinPrimitives(join, camera_centers, &fit->primitives);
    fit->mesh = MeshPrimitives(fit->primitives, options.cell_size * scale.size);
    for (glm::dvec3& v : fit->mesh.vertices) v += scale.center;
  }
  auto to_world = [&](ProxyPrimitive& c) {
    c.plane.offset += glm::dot(c.plane.normal, scale.center);
    c.rect.center += scale.center;
    c.box.center += scale.center;
  };
  for (ProxyPrimitive& c : fit->candidates) to_world(c);
  for (ProxyPrimitive& c : fit->primitives) to_world(c);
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
  for (const double degrees : {level_tolerance_deg, snap_tolerance_deg, vertical_tolerance_deg,
                               box_wall_tolerance_deg, box_face_tolerance_deg}) {
    if (!(degrees > 0.0 && degrees < 90.0)) return fail("the tolerance angles must be in (0, 90) degrees");
  }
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
  // The scene's units; the residual scale and the inlier threshold follow from them.
  fit.scale = MeasureProxyScale(input, options.seed);
  const ProxyScale& scale = fit.scale;
  end_stage("scale");
  fit.sigma = std::max(scale.noise, options.detail * scale.size);
  fit.threshold = options.inlier_sigmas * fit.sigma;
  const LocalPoints points = ToLocalPoints(input, scale.center);
  std::vector<glm::dvec3> camera_centers;
  for (const ProxyCamera& c : input.cameras) camera_centers.push_back(c.center - scale.center);
  const glm::dvec3 up = InitialUp(scale, &fit);

  std::vector<DetectedPlane> detected = DetectCandidatePlanes(points, scale, fit, options, end_stage);
  end_stage("planes");
  const int box_index = FitCandidates(points, camera_centers, options, std::move(detected), up, &fit);
  end_stage("primitives");
  SelectModel(points, scale, options, box_index, &fit);
  end_stage("selection");
  JoinAndMesh(scale, camera_centers, options, &fit);
  end_stage("join+mesh");
  fit.seconds = total.Seconds();
  return fit;
}

}  // namespace vdtm
