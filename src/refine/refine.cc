#include "refine/refine.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "core/error.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "refine/mesh_alignment.h"
#include "refine/refiner.h"
#include "refine/surface_samples.h"
#include "render/source_view.h"

namespace vdtm {
namespace refine_detail {

void Refiner::CollectPointObservations() {
  std::unordered_map<uint32_t, size_t> camera_index;
  for (size_t c = 0; c < input_.cameras.size(); ++c) camera_index[input_.cameras[c].camera_id] = c;
  std::unordered_map<uint32_t, size_t> image_index;
  for (size_t i = 0; i < input_.images.size(); ++i) {
    camera_of_image_.push_back(camera_index.at(input_.images[i].camera_id));
    image_index[input_.images[i].image_id] = i;
  }
  for (size_t k = 0; k < input_.points3D.size(); ++k)
    point_index_[input_.points3D[k].point3D_id] = k;
  point_count_.assign(input_.images.size(), 0);
  for (size_t k = 0; k < input_.points3D.size(); ++k) {
    const Point3D& point = input_.points3D[k];
    if (point.track.size() < 2) continue;
    for (const TrackElement& element : point.track) {
      const auto it = image_index.find(element.image_id);
      if (it == image_index.end()) continue;
      const Image& image = input_.images[it->second];
      if (element.point2D_idx >= image.points2D.size()) continue;
      const glm::dvec2 xy = image.points2D[element.point2D_idx].xy;
      // Only observations in front of the camera at the start (the cost then always evaluates
      // at the initial point).
      if (!input_.CameraOf(image).ImageFromCam(image.cam_from_world * point.xyz)) continue;
      observations_.push_back({it->second, k, xy.x, xy.y});
      ++point_count_[it->second];
    }
  }
}

void Refiner::PreparePhotometric(const TriangleMesh* mesh, const std::vector<RefinePhoto>& photos,
                                 TriangleMesh* aligned_mesh, RefineReport* report) {
  const size_t n = input_.images.size();
  photometric_count_.assign(n, 0);
  TriangleMesh moved;
  const TriangleMesh* proxy = mesh;
  if (mesh != nullptr && options_.align_mesh) {
    std::vector<glm::dvec3> points;
    for (const Point3D& p : input_.points3D) {
      if (p.track.size() >= 2) points.push_back(p.xyz);
    }
    const MeshAlignment alignment = AlignMeshToPoints(*mesh, points);
    report->mesh_aligned = true;
    report->aligned_from_mesh = alignment.aligned_from_mesh;
    report->mesh_distance_before = alignment.median_distance_before;
    report->mesh_distance_after = alignment.median_distance_after;
    moved = *mesh;
    for (glm::dvec3& v : moved.vertices) v = alignment.aligned_from_mesh * v;
    if (aligned_mesh != nullptr) *aligned_mesh = moved;
    proxy = &moved;
  }
  bool have_photos = photos.size() == n;
  for (const RefinePhoto& photo : photos) have_photos = have_photos && photo.srgb != nullptr;
  if (options_.photometric_weight <= 0.0 || proxy == nullptr || !have_photos || n < 2) {
    if (options_.photometric_weight > 0.0) {
      report->warnings.push_back(proxy == nullptr ? "no proxy mesh: photometric term off"
                                                  : "no photos: photometric term off");
    }
    return;
  }
  pyramids_.resize(n);
  tbb::parallel_for(size_t{0}, n, [&](size_t i) {
    pyramids_[i] = std::make_unique<GreyPyramid>(*photos[i].srgb, options_.pyramid_levels,
                                                 options_.blur_sigma_pixels);
  });
  std::vector<const Image8*> rgb(n);
  std::vector<const std::vector<uint8_t>*> validity(n);
  std::vector<const GreyPyramid*> pyramids(n);
  for (size_t i = 0; i < n; ++i) {
    rgb[i] = photos[i].srgb;
    validity[i] = photos[i].validity;
    pyramids[i] = pyramids_[i].get();
  }
  SurfaceSampleOptions sample_options;
  sample_options.max_samples = options_.max_samples;
  sample_options.heldout_fraction = options_.heldout_fraction;
  sample_options.border_pixels = 2.0 * (1 << (options_.pyramid_levels - 1)) + 2.0;
  sample_options.seed = options_.seed;
  const std::vector<SurfaceSample> samples =
      SelectSurfaceSamples(input_, *proxy, rgb, validity, pyramids, sample_options);
  for (const SurfaceSample& s : samples) {
    const glm::dvec3 p = s.point_in_world;  // re-centred once the origin is known
    samples_.push_back({{p.x, p.y, p.z}, s.photos, s.heldout});
    report->heldout_samples += s.heldout;
    if (!s.heldout) {
      for (uint32_t j : s.photos) ++photometric_count_[j];
    }
  }
  report->samples = samples_.size();
  photometric_ = report->samples > report->heldout_samples;
  if (!photometric_)
    report->warnings.push_back("no proxy samples seen by two photos: photometric term off");
}

std::vector<std::array<double, 3>> Refiner::SamplesIn(const State& state) const {
  const glm::dvec3 shift = origin_ - state.origin;
  std::vector<std::array<double, 3>> points(samples_.size());
  for (size_t s = 0; s < samples_.size(); ++s) {
    for (int a = 0; a < 3; ++a) points[s][a] = samples_[s].point[a] + shift[a];
  }
  return points;
}

State Refiner::InitialState() const {
  State state;
  state.origin = origin_;
  for (const Image& image : input_.images) {
    State::Pose pose;
    const glm::dquat& q = image.cam_from_world.rotation;
    pose.rotation = {q.w, q.x, q.y, q.z};
    const glm::dvec3 c = image.CenterInWorld() - origin_;
    pose.center = {c.x, c.y, c.z};
    state.poses.push_back(pose);
  }
  for (const Camera& camera : input_.cameras) state.cameras.push_back(camera.params);
  for (const Point3D& point : input_.points3D) {
    const glm::dvec3 p = point.xyz - origin_;
    state.points.push_back({p.x, p.y, p.z});
  }
  return state;
}

void Refiner::SolveLevelOfFreedom(State* state, RefineFreedom freedom, RefineReport* report) {
  // The sparse points first (cheap, and it brings the poses into the photometric basin), then the
  // datum is restored so that the proxy and the cameras agree before the photometric solves.
  if (!observations_.empty()) {
    report->stages.push_back(Solve(state, freedom, -1));
    RestoreDatum(state);
  }
  if (!photometric_) return;
  int levels = options_.pyramid_levels;
  for (const auto& pyramid : pyramids_) levels = std::min(levels, pyramid->levels());
  // The proxy holds the frame during these; the caller restores the datum afterwards.
  for (int level = levels - 1; level >= 0; --level) {
    report->stages.push_back(Solve(state, freedom, level));
  }
}

RefineResiduals Refiner::Evaluate(const State& state) const {
  RefineResiduals r;
  std::vector<double> errors;
  double sum = 0.0;
  for (const PointObservation& o : observations_) {
    const auto pixel = Project(state, o.image, state.points[o.point].data());
    if (!pixel) continue;
    const double e = glm::length(*pixel - glm::dvec2(o.x, o.y));
    errors.push_back(e);
    sum += e * e;
  }
  r.reprojection_count = errors.size();
  if (!errors.empty()) {
    r.reprojection_rms_pixels = std::sqrt(sum / errors.size());
    r.reprojection_median_pixels = Median(errors);
  }
  if (pyramids_.empty()) return r;
  double fit_sum = 0.0, heldout_sum = 0.0, heldout_robust = 0.0;
  std::vector<double> values;
  const std::vector<std::array<double, 3>> sample_points = SamplesIn(state);
  for (size_t s = 0; s < samples_.size(); ++s) {
    const Sample& sample = samples_[s];
    values.clear();
    for (uint32_t j : sample.photos) {
      const auto pixel = Project(state, j, sample_points[s].data());
      if (pixel) values.push_back(pyramids_[j]->Sample(0, pixel->x, pixel->y));
    }
    if (values.size() < 2) continue;
    double mean = 0.0;
    for (double v : values) mean += v;
    mean /= values.size();
    double squares = 0.0, robust = 0.0;
    for (double v : values) {
      const double d = (v - mean) / options_.photometric_sigma;
      squares += (v - mean) * (v - mean);
      robust += std::log1p(d * d);
    }
    if (sample.heldout) {
      heldout_sum += squares;
      heldout_robust += robust;
      r.heldout_count += values.size();
    } else {
      fit_sum += squares;
      r.photometric_count += values.size();
    }
  }
  if (r.photometric_count > 0) r.photometric_rms = std::sqrt(fit_sum / r.photometric_count);
  if (r.heldout_count > 0) {
    r.heldout_rms = std::sqrt(heldout_sum / r.heldout_count);
    r.heldout_robust =
        options_.photometric_sigma * options_.photometric_sigma * heldout_robust / r.heldout_count;
  }
  return r;
}

void Refiner::WriteOutput(const State& state, Reconstruction* output) const {
  *output = input_;
  for (size_t i = 0; i < output->images.size(); ++i) {
    const State::Pose& pose = state.poses[i];
    Rigid3d& cam_from_world = output->images[i].cam_from_world;
    cam_from_world.rotation = glm::normalize(
        glm::dquat(pose.rotation[0], pose.rotation[1], pose.rotation[2], pose.rotation[3]));
    const glm::dvec3 center =
        state.origin + glm::dvec3(pose.center[0], pose.center[1], pose.center[2]);
    cam_from_world.translation = -(cam_from_world.rotation * center);
  }
  for (size_t c = 0; c < output->cameras.size(); ++c) output->cameras[c].params = state.cameras[c];
  std::vector<double> error_sum(output->points3D.size(), 0.0);
  std::vector<int> error_count(output->points3D.size(), 0);
  for (const PointObservation& o : observations_) {
    const auto pixel = Project(state, o.image, state.points[o.point].data());
    if (!pixel) continue;
    error_sum[o.point] += glm::length(*pixel - glm::dvec2(o.x, o.y));
    ++error_count[o.point];
  }
  for (size_t k = 0; k < output->points3D.size(); ++k) {
    Point3D& point = output->points3D[k];
    if (!options_.fix_points) {
      point.xyz =
          state.origin + glm::dvec3(state.points[k][0], state.points[k][1], state.points[k][2]);
    }
    if (error_count[k] > 0) point.error = error_sum[k] / error_count[k];
  }
  output->RebuildIndex();
}

State Refiner::TryLevelsOfFreedom(const State& initial, RefineReport* report) {
  std::vector<RefineFreedom> levels = {options_.freedom};
  if (options_.auto_freedom) {
    levels = {RefineFreedom::kPoses, RefineFreedom::kPosesFocal, RefineFreedom::kAllIntrinsics};
    if (report->heldout_samples == 0 || !photometric_) {
      report->warnings.push_back("--free auto needs held-out photometric samples; kept poses only");
      levels = {RefineFreedom::kPoses};
    }
  }
  State kept = initial;
  double kept_error = 0.0, kept_reprojection = 0.0;
  for (size_t t = 0; t < levels.size(); ++t) {
    State state = kept;
    SolveLevelOfFreedom(&state, levels[t], report);
    // Scored in the frame the proxy held; then the datum is restored (a rough proxy pulls the
    // whole rig a little, which the datum undoes and the scores must not see).
    const RefineResiduals residuals = Evaluate(state);
    RestoreDatum(&state);
    RefineTrial trial;
    trial.freedom = levels[t];
    trial.heldout_rms = residuals.heldout_rms;
    trial.heldout_robust = residuals.heldout_robust;
    trial.reprojection_rms_pixels = residuals.reprojection_rms_pixels;
    if (t == 0) {
      trial.kept = true;
    } else {
      trial.improvement =
          kept_error > 0.0 ? (kept_error - residuals.heldout_robust) / kept_error : 0.0;
      trial.reprojection_improvement =
          kept_reprojection > 0.0
              ? (kept_reprojection - residuals.reprojection_rms_pixels) / kept_reprojection
              : 0.0;
      const double t_min = options_.auto_threshold;
      trial.kept = trial.improvement > -t_min &&
                   (trial.improvement > t_min || trial.reprojection_improvement > t_min);
    }
    if (trial.kept) {
      kept = std::move(state);
      kept_error = residuals.heldout_robust;
      kept_reprojection = residuals.reprojection_rms_pixels;
      report->freedom = levels[t];
    }
    report->trials.push_back(trial);
  }
  return kept;
}

RefineReport Refiner::Run(const TriangleMesh* mesh, const std::vector<RefinePhoto>& photos,
                          Reconstruction* output, TriangleMesh* aligned_mesh) {
  const Stopwatch stopwatch;
  threads_ = options_.num_threads > 0
                 ? options_.num_threads
                 : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  RefineReport report;
  report.scene_size = SceneSize(input_, mesh);
  CollectPointObservations();
  PreparePhotometric(mesh, photos, aligned_mesh, &report);
  ChooseFixedAndGauge(&report);

  const State initial = InitialState();
  report.before = Evaluate(initial);

  const State kept = TryLevelsOfFreedom(initial, &report);
  report.after = Evaluate(kept);
  report.freed_parameters = FreedParameters(report.freedom);
  WriteOutput(kept, output);
  report.datum_points = last_datum_points_;
  report.datum_median_residual = last_datum_residual_;
  if (!options_.fix_points) report.points = PointChange(input_, *output, report.scene_size);
  report.cameras = CameraChanges(*output, report.scene_size);
  report.seconds = stopwatch.Seconds();
  return report;
}

}  // namespace refine_detail

const char* RefineFreedomName(RefineFreedom freedom) {
  switch (freedom) {
    case RefineFreedom::kPoses:
      return "poses";
    case RefineFreedom::kPosesFocal:
      return "poses+focal";
    case RefineFreedom::kAllIntrinsics:
      return "all-intrinsics";
  }
  return "?";
}

size_t RefineMemoryBytes(size_t pixels, size_t faces) {
  return static_cast<size_t>(static_cast<double>(pixels) *
                             (4.0 * 4.0 / 3.0 + SourceBytesPerPixel(faces)));
}

bool RefineOptions::Validate(std::string* why) const {
  const auto fail = [why](const char* message) {
    *why = message;
    return false;
  };
  if (!(auto_threshold >= 0.0 && auto_threshold < 1.0))
    return fail("auto threshold must lie in [0, 1)");
  if (!(photometric_weight >= 0.0 && photometric_weight <= 1e6)) {
    return fail("photometric weight must lie in [0, 1e6]");
  }
  if (!(reprojection_sigma_pixels > 0.0 && reprojection_sigma_pixels < 1e4)) {
    return fail("reprojection loss scale must lie in (0, 1e4) pixels");
  }
  if (!(photometric_sigma > 0.0 && photometric_sigma <= 1.0)) {
    return fail("photometric loss scale must lie in (0, 1] grey levels");
  }
  if (pyramid_levels < 1 || pyramid_levels > 8) return fail("pyramid levels must lie in [1, 8]");
  if (!(blur_sigma_pixels >= 0.0 && blur_sigma_pixels <= 20.0)) {
    return fail("blur must lie in [0, 20] pixels");
  }
  if (max_samples < 0) return fail("samples must be >= 0");
  if (!(heldout_fraction >= 0.0 && heldout_fraction < 1.0)) {
    return fail("held-out fraction must lie in [0, 1)");
  }
  if (max_iterations < 1) return fail("iterations must be >= 1");
  // A pose has 6 degrees of freedom: a sparse observation constrains 2 of them, a photometric
  // one 1. Below these counts a freed pose is undetermined and drifts.
  if (min_observations < 3) {
    return fail("the sparse-point observations that free a pose must be >= 3 (a pose has 6 "
                "degrees of freedom, each observation constrains 2)");
  }
  if (min_photometric < 6) {
    return fail("the photometric observations that free a pose must be >= 6 (a pose has 6 "
                "degrees of freedom, each observation constrains 1)");
  }
  if (num_threads < 0) return fail("threads must be >= 0");
  return true;
}

std::string RefineInputProblem(const Reconstruction& input) {
  size_t anchored = 0;
  for (const Point3D& point : input.points3D) anchored += point.track.size() >= 2;
  if (anchored > 0) return "";
  return "the model has no 3D points seen by two images (" + std::to_string(input.points3D.size()) +
         " points in all): refine anchors the poses on them, so there is nothing to refine against";
}

RefineReport RefineReconstruction(const Reconstruction& input, const TriangleMesh* mesh,
                                  const std::vector<RefinePhoto>& photos,
                                  const RefineOptions& options, Reconstruction* output,
                                  TriangleMesh* aligned_mesh) {
  std::string why;
  VDTM_CHECK_MSG(options.Validate(&why), why);
  VDTM_CHECK(output != nullptr);
  refine_detail::Refiner refiner(input, options);
  return refiner.Run(mesh, photos, output, aligned_mesh);
}

}  // namespace vdtm
