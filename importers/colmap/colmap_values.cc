#include "importers/colmap/colmap_values.h"

#include <cmath>
#include <filesystem>
#include <limits>

#include "core/format.h"

namespace vdtm::colmap_detail {

namespace {
std::string NumberText(double value) {
  return Format("%g", value);
}
}  // namespace

void FailNotFinite(double value, const InputLocation& where, std::string_view what) {
  throw InputError(where, std::string(what) + " is not a finite number (" + NumberText(value) + ")");
}

glm::dquat CheckedQuaternion(double qw, double qx, double qy, double qz,
                             const InputLocation& where) {
  CheckFinite(qw, where, "QW");
  CheckFinite(qx, where, "QX");
  CheckFinite(qy, where, "QY");
  CheckFinite(qz, where, "QZ");
  const double norm = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  // Writers round quaternions to a few digits, so near-unit ones are normalised; a (near) zero
  // one carries no rotation at all.
  if (!(norm > 1e-6)) {
    throw InputError(where, "rotation quaternion (QW QX QY QZ) is zero; expected a unit quaternion");
  }
  // Unit to rounding: kept bit for bit, so that a binary round trip is exact.
  if (std::abs(norm - 1.0) <= 8 * std::numeric_limits<double>::epsilon()) {
    return glm::dquat(qw, qx, qy, qz);
  }
  return glm::dquat(qw / norm, qx / norm, qy / norm, qz / norm);
}

CameraModelId CheckedModelId(int64_t model_id, const InputLocation& where) {
  const CameraModelInfo* info = FindCameraModel(static_cast<int>(model_id));
  if (model_id < 0 || model_id > 1000 || info == nullptr) {
    throw InputError(where, "unsupported camera model id " + std::to_string(model_id) +
                                " (COLMAP 3.8 defines 0..10)");
  }
  return info->id;
}

void CheckCamera(const Camera& camera, const InputLocation& where) {
  const CameraModelInfo& info = GetCameraModel(camera.model);
  if (static_cast<int>(camera.params.size()) != info.num_params) {
    throw InputError(where, "camera " + std::to_string(camera.camera_id) + " (" +
                                std::string(info.name) + ") has " +
                                std::to_string(camera.params.size()) + " parameters; expected " +
                                std::to_string(info.num_params) + " (" +
                                std::string(info.params_info) + ")");
  }
  if (camera.width == 0 || camera.height == 0) {
    throw InputError(where, "camera " + std::to_string(camera.camera_id) +
                                " has a zero image size; expected WIDTH and HEIGHT > 0");
  }
  constexpr uint64_t kMaxSide = 1u << 20;  // a million pixels a side: beyond any sensor
  if (camera.width > kMaxSide || camera.height > kMaxSide) {
    throw InputError(where, "camera " + std::to_string(camera.camera_id) + " has image size " +
                                std::to_string(camera.width) + "x" + std::to_string(camera.height) +
                                "; expected at most " + std::to_string(kMaxSide) + " a side");
  }
  for (size_t i = 0; i < camera.params.size(); ++i) {
    CheckFinite(camera.params[i], where, "camera parameter " + std::to_string(i + 1));
  }
  for (int idx : info.focal_idxs) {
    if (!(camera.params[idx] > 0.0)) {
      throw InputError(where, "camera " + std::to_string(camera.camera_id) +
                                  " has a non-positive focal length (" +
                                  NumberText(camera.params[idx]) + ")");
    }
  }
}

void CheckImageName(const std::string& name, const InputLocation& where) {
  if (name.empty()) throw InputError(where, "empty image NAME");
  const std::filesystem::path path(name);
  if (path.is_absolute() || name.front() == '/' || name.front() == '\\') {
    throw InputError(where, "image name '" + name +
                                "' is an absolute path; expected a path inside the images folder");
  }
  for (const auto& part : path) {
    if (part == "..") {
      throw InputError(where, "image name '" + name +
                                  "' escapes the images folder through '..'");
    }
  }
}

}  // namespace vdtm::colmap_detail
