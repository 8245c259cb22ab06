// What the refinement's report says about the result (refine.h's RefineReport).
#include <algorithm>
#include <sstream>

#include "core/statistics.h"
#include "refine/refiner.h"

namespace vdtm::refine_detail {
namespace {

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

}  // namespace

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

std::vector<std::string> Refiner::FreedParameters(RefineFreedom freedom) const {
  std::vector<std::string> lines;
  for (size_t c = 0; c < input_.cameras.size(); ++c) {
    bool used = false;
    for (size_t i = 0; i < input_.images.size(); ++i)
      used |= camera_of_image_[i] == c && !fixed_[i];
    const std::vector<int> freed = FreedIndices(input_.cameras[c], freedom);
    if (!used || freed.empty()) continue;
    const std::vector<std::string> names = ParamNames(input_.cameras[c]);
    std::string line = "camera " + std::to_string(input_.cameras[c].camera_id) + " (" +
                       std::string(GetCameraModel(input_.cameras[c].model).name) + "):";
    for (int k : freed) line += " " + names[static_cast<size_t>(k)];
    lines.push_back(line);
  }

  return lines;
}

std::vector<RefineCameraChange> Refiner::CameraChanges(const Reconstruction& output, double scene_size) const {
  std::vector<RefineCameraChange> changes;
  for (size_t i = 0; i < input_.images.size(); ++i) {
    RefineCameraChange change;
    const Image& before = input_.images[i];
    const Image& after = output.images[i];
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
    change.center_shift = glm::length(after.CenterInWorld() - before.CenterInWorld());
    change.center_shift_fraction = change.center_shift / scene_size;
    changes.push_back(change);
  }
  return changes;
}

}  // namespace vdtm::refine_detail
