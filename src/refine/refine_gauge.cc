// Which photos keep their poses, the reference and the origin, the gauge of the sparse-point
// solves and the datum restored after them (refine.h explains the choice).
#include <optional>

#include "core/statistics.h"
#include "refine/refiner.h"
#include "refine/similarity.h"

namespace vdtm::refine_detail {

void Refiner::ChooseFixedAndGauge(RefineReport* report) {
  const size_t n = input_.images.size();
  fixed_.assign(n, false);
  for (size_t i = 0; i < n; ++i) {
    if (point_count_[i] < options_.min_observations &&
        photometric_count_[i] < options_.min_photometric) {
      fixed_[i] = true;
      report->warnings.push_back(input_.images[i].name + ": " + std::to_string(point_count_[i]) +
                                 " sparse-point observations and " +
                                 std::to_string(photometric_count_[i]) +
                                 " photometric ones are too few to constrain its pose; left fixed");
    }
  }
  // The reference: the free image seen with the most constraints; the origin sits at its centre.
  int reference = -1;
  for (size_t i = 0; i < n; ++i) {
    if (fixed_[i]) continue;
    if (reference < 0 || point_count_[i] + photometric_count_[i] >
                             point_count_[reference] + photometric_count_[reference]) {
      reference = static_cast<int>(i);
    }
  }
  if (reference >= 0) origin_ = input_.images[reference].CenterInWorld();
  if (options_.fix_points) {
    report->gauge = "the sparse points are held fixed and define the frame";
  }
  if (!options_.fix_points && reference >= 0) {
    double farthest = 0.0;
    for (size_t i = 0; i < n; ++i) {
      if (fixed_[i] || static_cast<int>(i) == reference) continue;
      const double d = glm::length(input_.images[i].CenterInWorld() - origin_);
      if (d > farthest) {
        farthest = d;
        sphere_image_ = static_cast<int>(i);
      }
    }
    reference_image_ = reference;
    ChooseDatumPoints();
    report->gauge = "sparse-point solves: " + input_.images[reference].name + " holds its pose";
    if (sphere_image_ >= 0) {
      report->gauge += " and " + input_.images[sphere_image_].name + " its distance to it";
    }
    if (photometric_) report->gauge += "; photometric solves: the fixed proxy holds the frame";
    report->gauge +=
        datum_points_.size() >= 3
            ? "; after each, cameras and points move together by the similarity that best maps " +
                  std::to_string(datum_points_.size()) +
                  " refined points back onto the input's (robust fit; the proxy's frame)"
            : "; after each, cameras and points move together by the similarity that best "
              "restores the input's camera centres (too few points near the scene)";
  }
  for (Sample& s : samples_) {
    for (int a = 0; a < 3; ++a) s.point[a] -= origin_[a];
  }
}

void Refiner::ChooseDatumPoints() {
  point_unit_.assign(input_.points3D.size(), 1.0);
  glm::dvec3 centroid(0.0);
  int cameras = 0;
  for (size_t i = 0; i < input_.images.size(); ++i) {
    if (fixed_[i]) continue;
    centroid += input_.images[i].CenterInWorld();
    ++cameras;
  }
  if (cameras == 0) return;
  centroid /= cameras;
  std::vector<bool> observed(input_.points3D.size(), false);
  for (const PointObservation& o : observations_) observed[o.point] = true;
  std::vector<double> distance(input_.points3D.size(), 0.0), observed_distances;
  for (size_t k = 0; k < input_.points3D.size(); ++k) {
    if (!observed[k]) continue;
    distance[k] = glm::length(input_.points3D[k].xyz - centroid);
    observed_distances.push_back(distance[k]);
  }
  const double typical = Median(observed_distances);
  if (!(typical > 0.0)) return;
  // Far points (depth nearly free, a lever arm that would decide the similarity) stay out of
  // the datum, and step in units of their distance relative to the typical point's
  // (ScaledPointManifold); near ones step in model units.
  constexpr double kNearScene = 10.0;
  for (size_t k = 0; k < input_.points3D.size(); ++k) {
    if (!observed[k]) continue;
    const double ratio = distance[k] / typical;
    if (ratio <= kNearScene) {
      datum_points_.push_back(k);
    } else {
      point_unit_[k] = ratio;
    }
  }
}

void Refiner::RestoreDatum(State* state) {
  if (options_.fix_points || reference_image_ < 0) return;
  std::vector<glm::dvec3> from, to;
  std::optional<Similarity3d> input_from_refined;
  last_datum_points_ = 0;
  if (datum_points_.size() >= 3) {
    for (size_t k : datum_points_) {
      const auto& p = state->points[k];
      from.push_back(state->origin + glm::dvec3(p[0], p[1], p[2]));
      to.push_back(input_.points3D[k].xyz);
    }
    if (const auto fit = FitSimilarityRobust(from, to)) {
      input_from_refined = fit->b_from_a;
      last_datum_points_ = from.size();
      last_datum_residual_ = fit->median_residual;
    }
  }
  if (!input_from_refined) {
    // Without usable points: the free photos' centres (the fixed ones keep their poses).
    from.clear();
    to.clear();
    for (size_t i = 0; i < input_.images.size(); ++i) {
      if (fixed_[i]) continue;
      const auto& c = state->poses[i].center;
      from.push_back(state->origin + glm::dvec3(c[0], c[1], c[2]));
      to.push_back(input_.images[i].CenterInWorld());
    }
    input_from_refined = FitSimilarity(from, to);
  }
  // In the refinement frame: x' = S(x + origin) - origin', with origin' the reference's new centre.
  if (!input_from_refined) return;
  const Similarity3d& s = *input_from_refined;
  const auto& rc = state->poses[static_cast<size_t>(reference_image_)].center;
  const glm::dvec3 new_origin = s * (state->origin + glm::dvec3(rc[0], rc[1], rc[2]));
  const auto move = [&](double* x) {
    const glm::dvec3 moved = s * (state->origin + glm::dvec3(x[0], x[1], x[2])) - new_origin;
    x[0] = moved.x;
    x[1] = moved.y;
    x[2] = moved.z;
  };
  const glm::dquat inverse = glm::conjugate(s.rotation);
  for (size_t i = 0; i < state->poses.size(); ++i) {
    State::Pose& pose = state->poses[i];
    if (fixed_[i]) {
      // Unmoved in the world: only re-expressed in the new frame.
      const glm::dvec3 c =
          state->origin + glm::dvec3(pose.center[0], pose.center[1], pose.center[2]) - new_origin;
      pose.center = {c.x, c.y, c.z};
      continue;
    }
    move(pose.center.data());
    // cam_from_input = cam_from_refined * refined_from_input.
    const glm::dquat q = glm::normalize(
        glm::dquat(pose.rotation[0], pose.rotation[1], pose.rotation[2], pose.rotation[3]) *
        inverse);
    pose.rotation = {q.w, q.x, q.y, q.z};
  }
  for (auto& p : state->points) move(p.data());
  state->origin = new_origin;
}

}  // namespace vdtm::refine_detail
