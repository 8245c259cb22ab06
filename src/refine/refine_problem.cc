// One Ceres solve of the refinement (refiner.h): the residual blocks of both terms, the parameter
// blocks' manifolds and constants (the sparse-point solves' gauge among them), the solver's
// options, and the stage it reports.
#include <algorithm>
#include <cmath>
#include <memory>

#include "core/stopwatch.h"
#include "refine/cost_functions.h"
#include "refine/refiner.h"

namespace vdtm::refine_detail {
namespace {

// Per-term normalisation (refine.h): each term's residuals share one Cauchy loss scaled by the
// term's weight over its residual count; null for a term without residuals.
std::unique_ptr<ceres::LossFunction> TermLoss(size_t blocks, double weight) {
  if (blocks == 0) return nullptr;
  return std::make_unique<ceres::ScaledLoss>(new ceres::CauchyLoss(1.0), weight / blocks, ceres::TAKE_OWNERSHIP);
}

RefineStage RunSolver(const ceres::Solver::Options& options, ceres::Problem* problem) {
  RefineStage stage;
  if (problem->NumResidualBlocks() == 0) {
    stage.termination = "nothing to solve";
    return stage;
  }
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  stage.iterations = static_cast<int>(summary.iterations.size()) - 1;
  stage.initial_cost = summary.initial_cost;
  stage.final_cost = summary.final_cost;
  stage.termination =
      std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " + summary.message;
  stage.jacobian_seconds = summary.jacobian_evaluation_time_in_seconds;
  stage.linear_solver_seconds = summary.linear_solver_time_in_seconds;
  stage.residual_blocks = problem->NumResidualBlocks();
  return stage;
}

void NormaliseRotations(State* state) {
  for (State::Pose& pose : state->poses) {
    double norm = 0.0;
    for (double v : pose.rotation) norm += v * v;
    norm = std::sqrt(norm);
    for (double& v : pose.rotation) v /= norm;
  }
}

}  // namespace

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

std::string LevelLabel(int level) { return level <= 0 ? "full" : "1/" + std::to_string(1 << level); }

void Refiner::AddReprojectionResiduals(ceres::LossFunction* loss, State* state, ceres::Problem* problem) const {
  for (const PointObservation& o : observations_) {
    if (fixed_[o.image] && options_.fix_points) continue;
    const size_t c = camera_of_image_[o.image];
    problem->AddResidualBlock(
        ReprojectionCost::Create(input_.cameras[c].model, o.x, o.y, options_.reprojection_sigma_pixels), loss,
        state->poses[o.image].rotation.data(), state->poses[o.image].center.data(), state->cameras[c].data(),
        state->points[o.point].data());
  }
}

void Refiner::AddPhotometricResiduals(ceres::LossFunction* loss, int level, State* state,
                                        std::vector<double>* colours,
                                        std::vector<std::array<double, 3>>* sample_points,
                                        ceres::Problem* problem) const {
  colours->assign(samples_.size(), 0.0);
  *sample_points = SamplesIn(*state);
  for (size_t s = 0; s < samples_.size(); ++s) {
    const Sample& sample = samples_[s];
    const double* point = (*sample_points)[s].data();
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
    (*colours)[s] = sum / count;
    for (uint32_t j : sample.photos) {
      if (!Project(*state, j, point)) continue;
      const size_t c = camera_of_image_[j];
      problem->AddResidualBlock(
          PhotometricCost::Create(input_.cameras[c].model, point, &pyramids_[j]->level(level),
                                  options_.photometric_sigma),
          loss, state->poses[j].rotation.data(), state->poses[j].center.data(), state->cameras[c].data(),
          &(*colours)[s]);
    }
  }
}

void Refiner::SetPoseBlocks(bool photometric, State* state, ceres::Problem* problem,
                            std::vector<bool>* camera_free) const {
  camera_free->assign(input_.cameras.size(), false);
  for (size_t i = 0; i < input_.images.size(); ++i) {
    double* rotation = state->poses[i].rotation.data();
    double* center = state->poses[i].center.data();
    if (!problem->HasParameterBlock(rotation)) continue;
    problem->SetManifold(rotation, new ceres::QuaternionManifold);
    if (fixed_[i]) {
      problem->SetParameterBlockConstant(rotation);
      problem->SetParameterBlockConstant(center);
      continue;
    }
    (*camera_free)[camera_of_image_[i]] = true;
    // Without photometric residuals nothing else holds the similarity gauge (see refine.h).
    if (!photometric && !options_.fix_points) {
      if (static_cast<int>(i) == reference_image_) {
        problem->SetParameterBlockConstant(rotation);
        problem->SetParameterBlockConstant(center);
      } else if (static_cast<int>(i) == sphere_image_) {
        problem->SetManifold(center, new ceres::SphereManifold<3>);
      }
    }
  }
}

void Refiner::SetCameraBlocks(RefineFreedom freedom, const std::vector<bool>& camera_free, State* state,
                              ceres::Problem* problem) const {
  for (size_t c = 0; c < input_.cameras.size(); ++c) {
    double* params = state->cameras[c].data();
    if (!problem->HasParameterBlock(params)) continue;
    const std::vector<int> freed = FreedIndices(input_.cameras[c], freedom);
    const int size = static_cast<int>(state->cameras[c].size());
    if (!camera_free[c] || freed.empty()) {
      problem->SetParameterBlockConstant(params);
    } else if (static_cast<int>(freed.size()) < size) {
      std::vector<int> constant;
      for (int k = 0; k < size; ++k) {
        if (!std::binary_search(freed.begin(), freed.end(), k)) constant.push_back(k);
      }
      problem->SetManifold(params, new ceres::SubsetManifold(size, constant));
    }
  }
}

void Refiner::SetPointBlocks(State* state, ceres::Problem* problem) const {
  for (size_t k = 0; k < state->points.size(); ++k) {
    double* p = state->points[k].data();
    if (!problem->HasParameterBlock(p)) continue;
    if (options_.fix_points) {
      problem->SetParameterBlockConstant(p);
    } else if (point_unit_[k] > 1.0) {
      problem->SetManifold(p, new ScaledPointManifold(point_unit_[k]));
    }
  }
}

ceres::Solver::Options Refiner::SolverOptions(const State& state, const ceres::Problem& problem, int level) const {
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = input_.images.size() <= 400 ? ceres::DENSE_SCHUR : ceres::ITERATIVE_SCHUR;
  solver.preconditioner_type = ceres::SCHUR_JACOBI;
  solver.num_threads = threads_;
  // The coarse levels only bring the poses into the finer levels' basin.
  solver.max_num_iterations = level > 0 ? std::min(options_.max_iterations, 5) : options_.max_iterations;
  solver.function_tolerance = 1e-5;
  solver.gradient_tolerance = 1e-10;
  // Ceres stops once |dx| <= tolerance |x| over the whole parameter vector, so points at
  // infinity-like depth (|p| ~ 1e12 scene sizes: they still fix rotations) would end the solve at
  // once. The tolerance is taken relative to the poses' part (re-centred, so scale-free) instead.
  double pose_norm2 = 0.0, all_norm2 = 0.0;
  for (const State::Pose& pose : state.poses) {
    for (double v : pose.rotation) pose_norm2 += v * v;
    for (double v : pose.center) pose_norm2 += v * v;
  }
  all_norm2 = pose_norm2;
  for (const auto& p : state.points) {
    if (problem.HasParameterBlock(p.data())) all_norm2 += p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
  }
  solver.parameter_tolerance = 1e-8 * std::sqrt(pose_norm2 / std::max(all_norm2, 1e-300));
  solver.logging_type = ceres::SILENT;
  return solver;
}

RefineStage Refiner::Solve(State* state, RefineFreedom freedom, int level) const {
  const Stopwatch stopwatch;
  size_t point_blocks = 0;
  for (const PointObservation& o : observations_) point_blocks += !(fixed_[o.image] && options_.fix_points);
  size_t photo_blocks = 0;
  const bool photometric = level >= 0 && photometric_;
  if (photometric) {
    for (const Sample& s : samples_) photo_blocks += s.heldout ? 0 : s.photos.size();
  }
  // The losses are this function's, not the problem's: a term may end up with no residual block
  // (every sample projecting outside its photos), and its loss must still be freed. Declared
  // before the problem, so that they outlive it.
  const std::unique_ptr<ceres::LossFunction> point_loss = TermLoss(point_blocks, 1.0);
  const std::unique_ptr<ceres::LossFunction> photo_loss =
      TermLoss(photo_blocks, point_blocks > 0 ? options_.photometric_weight : 1.0);
  std::vector<double> colours;
  std::vector<std::array<double, 3>> sample_points;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);

  AddReprojectionResiduals(point_loss.get(), state, &problem);
  if (photo_blocks > 0) AddPhotometricResiduals(photo_loss.get(), level, state, &colours, &sample_points, &problem);
  std::vector<bool> camera_free;
  SetPoseBlocks(photometric, state, &problem, &camera_free);
  SetCameraBlocks(freedom, camera_free, state, &problem);
  SetPointBlocks(state, &problem);

  RefineStage stage = RunSolver(SolverOptions(*state, problem, level), &problem);
  stage.label = std::string(RefineFreedomName(freedom)) +
                (photometric ? ", photometric at " + LevelLabel(level) : ", sparse points only");
  NormaliseRotations(state);
  stage.seconds = stopwatch.Seconds();
  return stage;
}

}  // namespace vdtm::refine_detail
