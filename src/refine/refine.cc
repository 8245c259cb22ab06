#include "refine/refine.h"

#include <ceres/ceres.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "core/error.h"
#include "core/statistics.h"
#include "core/stopwatch.h"
#include "refine/cost_functions.h"
#include "refine/image_pyramid.h"
#include "refine/mesh_alignment.h"
#include "refine/surface_samples.h"
#include "render/source_view.h"

namespace vdtm {
namespace {

// The unknowns, in the refinement frame (world - origin).
struct State {
  struct Pose {
    std::array<double, 4> rotation{1.0, 0.0, 0.0, 0.0};  // cam_from_world, (w, x, y, z)
    std::array<double, 3> centre{0.0, 0.0, 0.0};
  };
  std::vector<Pose> poses;                    // per model image
  std::vector<std::vector<double>> cameras;   // per model camera
  std::vector<std::array<double, 3>> points;  // per model point
  glm::dvec3 origin{0.0};                     // world position of the frame's origin
};

struct PointObservation {
  size_t image;
  size_t point;
  double x, y;
};

struct Sample {
  std::array<double, 3> point;  // refinement frame
  std::vector<uint32_t> photos;
  bool heldout;
};

// Indices of a camera's parameters freed at `freedom`.
std::vector<int> FreedIndices(const Camera& camera, RefineFreedom freedom) {
  const CameraModelInfo& info = GetCameraModel(camera.model);
  std::vector<int> freed;
  if (freedom == RefineFreedom::kPoses) return freed;
  freed = info.focal_idxs;
  if (freedom == RefineFreedom::kAllIntrinsics) {
    freed.insert(freed.end(), info.pp_idxs.begin(), info.pp_idxs.end());
    freed.insert(freed.end(), info.extra_idxs.begin(), info.extra_idxs.end());
  }
  std::sort(freed.begin(), freed.end());
  return freed;
}

std::vector<std::string> ParamNames(const Camera& camera) {
  std::vector<std::string> names;
  std::stringstream in{std::string(GetCameraModel(camera.model).params_info)};
  std::string name;
  while (std::getline(in, name, ',')) {
    name.erase(0, name.find_first_not_of(' '));
    names.push_back(name);
  }
  return names;
}

std::string LevelLabel(int level) {
  return level <= 0 ? "full" : "1/" + std::to_string(1 << level);
}

class Refiner {
 public:
  Refiner(const Reconstruction& input, const RefineOptions& options)
      : input_(input), options_(options) {}

  RefineReport Run(const TriangleMesh* mesh, const std::vector<RefinePhoto>& photos,
                   Reconstruction* output, TriangleMesh* aligned_mesh);

 private:
  void CollectPointObservations();
  void PreparePhotometric(const TriangleMesh* mesh, const std::vector<RefinePhoto>& photos,
                          TriangleMesh* aligned_mesh, RefineReport* report);
  void ChooseFixedAndGauge(RefineReport* report);
  // datum_points_ and point_unit_, from the points' distances to the free cameras' centroid.
  void ChooseDatumPoints();
  State InitialState() const;
  // One Ceres solve; `level` < 0 leaves the photometric term out.
  RefineStage Solve(State* state, RefineFreedom freedom, int level) const;
  // The coarse-to-fine sequence of solves for one level of freedom.
  void SolveLevelOfFreedom(State* state, RefineFreedom freedom, RefineReport* report);
  // The datum (refine.h): moves cameras and points together by the similarity that best maps
  // the refined points back onto the input's (robustly; the camera centres onto the input's
  // when there are too few points), then re-centres the frame on the reference.
  void RestoreDatum(State* state);
  // The samples in the state's frame.
  std::vector<std::array<double, 3>> SamplesIn(const State& state) const;
  RefineResiduals Evaluate(const State& state) const;
  void WriteOutput(const State& state, Reconstruction* output) const;

  std::optional<glm::dvec2> Project(const State& state, size_t image, const double* point) const {
    const State::Pose& pose = state.poses[image];
    const double relative[3] = {point[0] - pose.centre[0], point[1] - pose.centre[1],
                                point[2] - pose.centre[2]};
    double in_cam[3], pixel[2];
    ceres::UnitQuaternionRotatePoint(pose.rotation.data(), relative, in_cam);
    const Camera& camera = input_.cameras[camera_of_image_[image]];
    if (!ImageFromCamT(camera.model, state.cameras[camera_of_image_[image]].data(), in_cam,
                       pixel)) {
      return std::nullopt;
    }
    return glm::dvec2(pixel[0], pixel[1]);
  }

  const Reconstruction& input_;
  const RefineOptions& options_;
  glm::dvec3 origin_{0.0};
  std::vector<size_t> camera_of_image_;
  std::unordered_map<uint64_t, size_t> point_index_;
  std::vector<PointObservation> observations_;
  std::vector<int> point_count_, photometric_count_;
  std::vector<std::unique_ptr<GreyPyramid>> pyramids_;
  std::vector<Sample> samples_;
  std::vector<bool> fixed_;
  int reference_image_ = -1;
  std::vector<size_t> datum_points_;  // the points near the scene that define the datum
  std::vector<double> point_unit_;    // per point: its step unit (ScaledPointManifold)
  size_t last_datum_points_ = 0;      // of the last RestoreDatum (0: camera centres)
  double last_datum_residual_ = 0.0;
  int sphere_image_ = -1;  // the image whose centre keeps its distance to the reference's
  bool photometric_ = false;
  int threads_ = 1;
};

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
    pose.centre = {c.x, c.y, c.z};
    state.poses.push_back(pose);
  }
  for (const Camera& camera : input_.cameras) state.cameras.push_back(camera.params);
  for (const Point3D& point : input_.points3D) {
    const glm::dvec3 p = point.xyz - origin_;
    state.points.push_back({p.x, p.y, p.z});
  }
  return state;
}

RefineStage Refiner::Solve(State* state, RefineFreedom freedom, int level) const {
  const Stopwatch stopwatch;
  ceres::Problem problem;
  const size_t n = input_.images.size();
  // Per-term normalisation (see refine.h): each term's residuals share one scaled loss.
  size_t point_blocks = 0;
  for (const PointObservation& o : observations_) {
    point_blocks += !(fixed_[o.image] && options_.fix_points);
  }
  size_t photo_blocks = 0;
  const bool photometric = level >= 0 && photometric_;
  if (photometric) {
    for (const Sample& s : samples_) photo_blocks += s.heldout ? 0 : s.photos.size();
  }
  ceres::LossFunction* point_loss = nullptr;
  if (point_blocks > 0) {
    point_loss = new ceres::ScaledLoss(new ceres::CauchyLoss(1.0), 1.0 / point_blocks,
                                       ceres::TAKE_OWNERSHIP);
  }
  ceres::LossFunction* photo_loss = nullptr;
  if (photo_blocks > 0) {
    const double weight =
        point_blocks > 0 ? options_.photometric_weight / photo_blocks : 1.0 / photo_blocks;
    photo_loss = new ceres::ScaledLoss(new ceres::CauchyLoss(1.0), weight, ceres::TAKE_OWNERSHIP);
  }

  for (const PointObservation& o : observations_) {
    if (fixed_[o.image] && options_.fix_points) continue;
    const size_t c = camera_of_image_[o.image];
    problem.AddResidualBlock(ReprojectionCost::Create(input_.cameras[c].model, o.x, o.y,
                                                      options_.reprojection_sigma_pixels),
                             point_loss, state->poses[o.image].rotation.data(),
                             state->poses[o.image].centre.data(), state->cameras[c].data(),
                             state->points[o.point].data());
  }

  std::vector<double> colours;
  std::vector<std::array<double, 3>> sample_points;
  size_t photo_added = 0;
  if (photo_blocks > 0) {
    colours.assign(samples_.size(), 0.0);
    sample_points = SamplesIn(*state);
    for (size_t s = 0; s < samples_.size(); ++s) {
      const Sample& sample = samples_[s];
      const double* point = sample_points[s].data();
      if (sample.heldout) continue;
      // The colour starts at its optimum for the current poses: the mean intensity.
      double sum = 0.0;
      int count = 0;
      for (uint32_t j : sample.photos) {
        const auto pixel = Project(*state, j, point);
        if (!pixel) continue;
        sum += pyramids_[j]->Sample(level, pixel->x, pixel->y);
        ++count;
      }
      if (count < 2) continue;
      colours[s] = sum / count;
      for (uint32_t j : sample.photos) {
        if (!Project(*state, j, point)) continue;
        const size_t c = camera_of_image_[j];
        problem.AddResidualBlock(
            PhotometricCost::Create(input_.cameras[c].model, point, &pyramids_[j]->level(level),
                                    options_.photometric_sigma),
            photo_loss, state->poses[j].rotation.data(), state->poses[j].centre.data(),
            state->cameras[c].data(), &colours[s]);
        ++photo_added;
      }
    }
  }
  if (photo_loss != nullptr && photo_added == 0) delete photo_loss;

  // Manifolds and constants.
  std::vector<bool> camera_free(input_.cameras.size(), false);
  for (size_t i = 0; i < n; ++i) {
    double* rotation = state->poses[i].rotation.data();
    double* centre = state->poses[i].centre.data();
    if (!problem.HasParameterBlock(rotation)) continue;
    problem.SetManifold(rotation, new ceres::QuaternionManifold);
    if (fixed_[i]) {
      problem.SetParameterBlockConstant(rotation);
      problem.SetParameterBlockConstant(centre);
      continue;
    }
    camera_free[camera_of_image_[i]] = true;
    // Without photometric residuals nothing else holds the similarity gauge (see refine.h).
    if (!photometric && !options_.fix_points) {
      if (static_cast<int>(i) == reference_image_) {
        problem.SetParameterBlockConstant(rotation);
        problem.SetParameterBlockConstant(centre);
      } else if (static_cast<int>(i) == sphere_image_) {
        problem.SetManifold(centre, new ceres::SphereManifold<3>);
      }
    }
  }
  for (size_t c = 0; c < input_.cameras.size(); ++c) {
    double* params = state->cameras[c].data();
    if (!problem.HasParameterBlock(params)) continue;
    const std::vector<int> freed = FreedIndices(input_.cameras[c], freedom);
    const int size = static_cast<int>(state->cameras[c].size());
    if (!camera_free[c] || freed.empty()) {
      problem.SetParameterBlockConstant(params);
    } else if (static_cast<int>(freed.size()) < size) {
      std::vector<int> constant;
      for (int k = 0; k < size; ++k) {
        if (!std::binary_search(freed.begin(), freed.end(), k)) constant.push_back(k);
      }
      problem.SetManifold(params, new ceres::SubsetManifold(size, constant));
    }
  }
  for (size_t k = 0; k < state->points.size(); ++k) {
    double* p = state->points[k].data();
    if (!problem.HasParameterBlock(p)) continue;
    if (options_.fix_points) {
      problem.SetParameterBlockConstant(p);
    } else if (point_unit_[k] > 1.0) {
      problem.SetManifold(p, new ScaledPointManifold(point_unit_[k]));
    }
  }

  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = n <= 400 ? ceres::DENSE_SCHUR : ceres::ITERATIVE_SCHUR;
  solver.preconditioner_type = ceres::SCHUR_JACOBI;
  solver.num_threads = threads_;
  // The coarse levels only bring the poses into the finer levels' basin.
  solver.max_num_iterations =
      level > 0 ? std::min(options_.max_iterations, 5) : options_.max_iterations;
  solver.function_tolerance = 1e-5;
  solver.gradient_tolerance = 1e-10;
  // Ceres stops once |dx| <= tolerance |x| over the whole parameter vector, so points at
  // infinity-like depth (|p| ~ 1e12 scene sizes: they still fix rotations) would end the solve at
  // once. The tolerance is taken relative to the poses' part (re-centred, so scale-free) instead.
  double pose_norm2 = 0.0, all_norm2 = 0.0;
  for (const State::Pose& pose : state->poses) {
    for (double v : pose.rotation) pose_norm2 += v * v;
    for (double v : pose.centre) pose_norm2 += v * v;
  }
  all_norm2 = pose_norm2;
  for (const auto& p : state->points) {
    if (problem.HasParameterBlock(p.data())) all_norm2 += p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
  }
  solver.parameter_tolerance = 1e-8 * std::sqrt(pose_norm2 / std::max(all_norm2, 1e-300));
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  RefineStage stage;
  stage.label = std::string(RefineFreedomName(freedom)) +
                (photometric ? ", photometric at " + LevelLabel(level) : ", sparse points only");
  if (problem.NumResidualBlocks() > 0) {
    ceres::Solve(solver, &problem, &summary);
    stage.iterations = static_cast<int>(summary.iterations.size()) - 1;
    stage.initial_cost = summary.initial_cost;
    stage.final_cost = summary.final_cost;
    stage.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) +
                        ": " + summary.message;
    stage.jacobian_seconds = summary.jacobian_evaluation_time_in_seconds;
    stage.linear_solver_seconds = summary.linear_solver_time_in_seconds;
    stage.residual_blocks = problem.NumResidualBlocks();
  } else {
    stage.termination = "nothing to solve";
  }
  for (State::Pose& pose : state->poses) {
    double norm = 0.0;
    for (double v : pose.rotation) norm += v * v;
    norm = std::sqrt(norm);
    for (double& v : pose.rotation) v /= norm;
  }
  stage.seconds = stopwatch.Seconds();
  return stage;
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
      const auto& c = state->poses[i].centre;
      from.push_back(state->origin + glm::dvec3(c[0], c[1], c[2]));
      to.push_back(input_.images[i].CenterInWorld());
    }
    input_from_refined = FitSimilarity(from, to);
  }
  // In the refinement frame: x' = S(x + origin) - origin', with origin' the reference's new centre.
  if (!input_from_refined) return;
  const Similarity3d& s = *input_from_refined;
  const auto& rc = state->poses[static_cast<size_t>(reference_image_)].centre;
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
          state->origin + glm::dvec3(pose.centre[0], pose.centre[1], pose.centre[2]) - new_origin;
      pose.centre = {c.x, c.y, c.z};
      continue;
    }
    move(pose.centre.data());
    // cam_from_input = cam_from_refined * refined_from_input.
    const glm::dquat q = glm::normalize(
        glm::dquat(pose.rotation[0], pose.rotation[1], pose.rotation[2], pose.rotation[3]) *
        inverse);
    pose.rotation = {q.w, q.x, q.y, q.z};
  }
  for (auto& p : state->points) move(p.data());
  state->origin = new_origin;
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
    const glm::dvec3 centre =
        state.origin + glm::dvec3(pose.centre[0], pose.centre[1], pose.centre[2]);
    cam_from_world.translation = -(cam_from_world.rotation * centre);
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

double SceneSize(const Reconstruction& model, const TriangleMesh* mesh) {
  if (mesh != nullptr && !mesh->vertices.empty()) {
    const double d = ComputeBoundingBox(*mesh).Diagonal();
    if (d > 0.0) return d;
  }
  // The points' 2nd..98th percentile box per axis (robust to stray points), else the cameras'.
  std::array<std::vector<double>, 3> axes;
  for (const Point3D& p : model.points3D) {
    for (int a = 0; a < 3; ++a) axes[a].push_back(p.xyz[a]);
  }
  if (axes[0].size() < 10) {
    for (const Image& image : model.images) {
      const glm::dvec3 c = image.CenterInWorld();
      for (int a = 0; a < 3; ++a) axes[a].push_back(c[a]);
    }
  }
  double squared = 0.0;
  for (auto& values : axes) {
    if (values.empty()) continue;
    std::sort(values.begin(), values.end());
    const size_t lo = values.size() / 50, hi = values.size() - 1 - values.size() / 50;
    squared += (values[hi] - values[lo]) * (values[hi] - values[lo]);
  }
  return squared > 0.0 ? std::sqrt(squared) : 1.0;
}

RefinePointChange PointChange(const Reconstruction& input, const Reconstruction& output,
                             double scene_size) {
  std::vector<double> moved;
  for (size_t k = 0; k < input.points3D.size(); ++k) {
    if (input.points3D[k].track.size() < 2) continue;
    moved.push_back(glm::length(output.points3D[k].xyz - input.points3D[k].xyz));
  }
  RefinePointChange change;
  change.count = moved.size();
  if (moved.empty()) return change;
  std::sort(moved.begin(), moved.end());
  change.median = Median(moved);
  change.p95 = moved[std::min(moved.size() - 1, moved.size() * 95 / 100)];
  change.max = moved.back();
  change.median_fraction = change.median / scene_size;
  change.p95_fraction = change.p95 / scene_size;
  change.max_fraction = change.max / scene_size;
  return change;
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

  std::vector<RefineFreedom> levels = {options_.freedom};
  if (options_.auto_freedom) {
    levels = {RefineFreedom::kPoses, RefineFreedom::kPosesFocal, RefineFreedom::kAllIntrinsics};
    if (report.heldout_samples == 0 || !photometric_) {
      report.warnings.push_back("--free auto needs held-out photometric samples; kept poses only");
      levels = {RefineFreedom::kPoses};
    }
  }
  State kept = initial;
  double kept_error = 0.0, kept_reprojection = 0.0;
  for (size_t t = 0; t < levels.size(); ++t) {
    State state = kept;
    SolveLevelOfFreedom(&state, levels[t], &report);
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
      report.freedom = levels[t];
    }
    report.trials.push_back(trial);
  }
  report.after = Evaluate(kept);

  for (size_t c = 0; c < input_.cameras.size(); ++c) {
    bool used = false;
    for (size_t i = 0; i < input_.images.size(); ++i)
      used |= camera_of_image_[i] == c && !fixed_[i];
    const std::vector<int> freed = FreedIndices(input_.cameras[c], report.freedom);
    if (!used || freed.empty()) continue;
    const std::vector<std::string> names = ParamNames(input_.cameras[c]);
    std::string line = "camera " + std::to_string(input_.cameras[c].camera_id) + " (" +
                       std::string(GetCameraModel(input_.cameras[c].model).name) + "):";
    for (int k : freed) line += " " + names[static_cast<size_t>(k)];
    report.freed_parameters.push_back(line);
  }

  WriteOutput(kept, output);
  report.datum_points = last_datum_points_;
  report.datum_median_residual = last_datum_residual_;
  if (!options_.fix_points) report.points = PointChange(input_, *output, report.scene_size);
  for (size_t i = 0; i < input_.images.size(); ++i) {
    RefineCameraChange change;
    const Image& before = input_.images[i];
    const Image& after = output->images[i];
    change.name = before.name;
    change.image_id = before.image_id;
    change.fixed = fixed_[i];
    if (fixed_[i]) {
      const bool too_few = point_count_[i] < options_.min_observations &&
                           photometric_count_[i] < options_.min_photometric;
      change.fixed_reason = too_few ? "too few constraints" : "";
    }
    change.point_observations = point_count_[i];
    change.photometric_observations = photometric_count_[i];
    change.rotation_deg =
        RotationAngleDegrees(before.cam_from_world.rotation, after.cam_from_world.rotation);
    change.centre_shift = glm::length(after.CenterInWorld() - before.CenterInWorld());
    change.centre_shift_fraction = change.centre_shift / report.scene_size;
    report.cameras.push_back(change);
  }
  report.seconds = stopwatch.Seconds();
  return report;
}

}  // namespace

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
  Refiner refiner(input, options);
  return refiner.Run(mesh, photos, output, aligned_mesh);
}

}  // namespace vdtm
