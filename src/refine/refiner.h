// The refinement's machinery behind RefineReconstruction (refine.h), one concept per file:
//   refine.cc          the sequence: observations, photometric samples, the levels of freedom
//                      tried in turn, the output model
//   refine_gauge.cc    fixed photos, the reference, the sparse-point solves' gauge and the datum
//   refine_problem.cc  one Ceres problem: residuals, manifolds and constants, solver options
//   refine_summary.cc  what the report says about the result
// Internal to the refine module.
#pragma once

#include <ceres/ceres.h>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "refine/image_pyramid.h"
#include "refine/refine.h"

namespace vdtm::refine_detail {

// The unknowns, in the refinement frame (world - origin).
struct State {
  struct Pose {
    std::array<double, 4> rotation{1.0, 0.0, 0.0, 0.0};  // cam_from_world, (w, x, y, z)
    std::array<double, 3> center{0.0, 0.0, 0.0};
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

// Indices of a camera's parameters freed at `freedom`, ascending.
std::vector<int> FreedIndices(const Camera& camera, RefineFreedom freedom);

// "full", "1/2", "1/4", ... for pyramid level 0, 1, 2, ...
std::string LevelLabel(int level);

// The scene's size: the proxy's diagonal, else the sparse points' robust box, else the cameras'.
double SceneSize(const Reconstruction& model, const TriangleMesh* mesh);

// How far the points seen by two images moved from `input` to `output`.
RefinePointChange PointChange(const Reconstruction& input, const Reconstruction& output, double scene_size);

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
  // Which photos keep their poses, the reference photo and the origin, the gauge of the
  // sparse-point solves (refine_gauge.cc).
  void ChooseFixedAndGauge(RefineReport* report);
  // datum_points_ and point_unit_, from the points' distances to the free cameras' centroid.
  void ChooseDatumPoints();
  State InitialState() const;
  // One Ceres solve; `level` < 0 leaves the photometric term out (refine_problem.cc).
  RefineStage Solve(State* state, RefineFreedom freedom, int level) const;
  // The pieces of one solve's problem (refine_problem.cc): the residual blocks of each term, then
  // the parameter blocks' manifolds and constants, the gauge among them; then the solver options.
  void AddReprojectionResiduals(ceres::LossFunction* loss, State* state, ceres::Problem* problem) const;
  // `colours` (one per sample) and `sample_points` must outlive the solve.
  void AddPhotometricResiduals(ceres::LossFunction* loss, int level, State* state,
                                 std::vector<double>* colours,
                                 std::vector<std::array<double, 3>>* sample_points,
                                 ceres::Problem* problem) const;
  // Sets *camera_free for the cameras of free photos.
  void SetPoseBlocks(bool photometric, State* state, ceres::Problem* problem,
                     std::vector<bool>* camera_free) const;
  void SetCameraBlocks(RefineFreedom freedom, const std::vector<bool>& camera_free, State* state,
                       ceres::Problem* problem) const;
  void SetPointBlocks(State* state, ceres::Problem* problem) const;
  ceres::Solver::Options SolverOptions(const State& state, const ceres::Problem& problem, int level) const;
  // The coarse-to-fine sequence of solves for one level of freedom.
  void SolveLevelOfFreedom(State* state, RefineFreedom freedom, RefineReport* report);
  // Every level of freedom asked for, each from the last one kept; returns the state kept and
  // records the trials and report->freedom.
  State TryLevelsOfFreedom(const State& initial, RefineReport* report);
  // The datum (refine.h): moves cameras and points together by the similarity that best maps
  // the refined points back onto the input's (robustly; the camera centres onto the input's
  // when there are too few points), then re-centres the frame on the reference.
  void RestoreDatum(State* state);
  // The samples in the state's frame.
  std::vector<std::array<double, 3>> SamplesIn(const State& state) const;
  RefineResiduals Evaluate(const State& state) const;
  void WriteOutput(const State& state, Reconstruction* output) const;
  // The report's parts (refine_summary.cc): the parameters freed at `freedom`, in words, and how
  // far each photo moved from the input to `output`.
  std::vector<std::string> FreedParameters(RefineFreedom freedom) const;
  std::vector<RefineCameraChange> CameraChanges(const Reconstruction& output, double scene_size) const;

  std::optional<glm::dvec2> Project(const State& state, size_t image, const double* point) const {
    const State::Pose& pose = state.poses[image];
    const double relative[3] = {point[0] - pose.center[0], point[1] - pose.center[1],
                                point[2] - pose.center[2]};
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

}  // namespace vdtm::refine_detail
