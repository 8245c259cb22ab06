#include "importers/project.h"

#include "importers/image_io.h"
#include "importers/reserved_blue.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// The status of `path`; a path that exists but cannot be looked at (permission denied on a
// folder above it) is an InputError with the OS's reason, not "not found".
fs::file_status StatusOf(const fs::path& path) {
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (error && error != std::errc::no_such_file_or_directory && error != std::errc::not_a_directory) {
    throw InputError(path.string(), "cannot access: " + error.message());
  }
  return status;
}

bool IsDir(const fs::path& path) { return fs::is_directory(StatusOf(path)); }

bool IsFile(const fs::path& path) { return fs::is_regular_file(StatusOf(path)); }

fs::path Override(const fs::path& given, const char* flag, bool want_dir) {
  if ((want_dir && !IsDir(given)) || (!want_dir && !IsFile(given))) {
    throw InputError(given.string(), std::string(flag) + " names " +
                                         (want_dir ? "a folder" : "a file") +
                                         " that does not exist");
  }
  return given;
}

}  // namespace

ProjectPaths ResolveProjectPaths(const ProjectOptions& options) {
  const fs::path& root = options.project_dir;
  if (!root.empty() && !IsDir(root)) {
    throw InputError(root.string(), "project folder not found; expected a COLMAP workspace "
                                    "(images/, sparse/0/ or sparse/, optional masks/ and "
                                    "proxy.ply or meshed-poisson.ply)");
  }
  ProjectPaths paths;
  if (!options.images_dir.empty()) {
    paths.images_dir = Override(options.images_dir, "--images", true);
  } else {
    paths.images_dir = root / "images";
    if (!IsDir(paths.images_dir)) {
      throw InputError(paths.images_dir.string(),
                       "images folder not found; expected the photographs here (or --images DIR)");
    }
  }
  if (!options.sparse_dir.empty()) {
    paths.sparse_dir = Override(options.sparse_dir, "--sparse", true);
  } else if (IsDir(root / "sparse" / "0")) {
    paths.sparse_dir = root / "sparse" / "0";
  } else if (IsDir(root / "sparse")) {
    paths.sparse_dir = root / "sparse";
  } else {
    throw InputError((root / "sparse").string(),
                     "COLMAP model not found; expected sparse/0/ or sparse/ (or --sparse DIR)");
  }
  if (!options.masks_dir.empty()) {
    paths.masks_dir = Override(options.masks_dir, "--masks", true);
  } else if (IsDir(root / "masks")) {
    paths.masks_dir = root / "masks";
  }
  if (!options.mesh_path.empty()) paths.mesh_path = Override(options.mesh_path, "--mesh", false);
  for (const char* name : kProjectMeshNames) {
    const fs::path candidate = root / name;
    if (!IsFile(candidate)) continue;
    if (paths.mesh_path.empty()) {
      paths.mesh_path = candidate;
    } else if (fs::weakly_canonical(candidate) != fs::weakly_canonical(paths.mesh_path)) {
      paths.other_meshes.push_back(candidate);
    }
  }
  if (IsFile(root / "fused.ply")) paths.fused_path = root / "fused.ply";
  return paths;
}

OutputPolicy ProjectInputs(const ProjectPaths& paths) {
  OutputPolicy policy;
  policy.AddInput(paths.images_dir, "photos folder");
  policy.AddInput(paths.masks_dir, "masks folder");
  policy.AddInput(paths.sparse_dir, "model folder");
  policy.AddInput(paths.mesh_path, "mesh file");
  return policy;
}

fs::path ResolveInside(const fs::path& folder, const std::string& name,
                       const std::string& what_for_errors) {
  const fs::path relative(name);
  if (name.empty() || relative.is_absolute() || relative.has_root_path()) {
    throw InputError(what_for_errors,
                     "'" + name + "' is not a relative path inside " + folder.string());
  }
  for (const auto& part : relative) {
    if (part == "..") {
      throw InputError(what_for_errors, "'" + name + "' escapes " + folder.string() +
                                            " through '..'");
    }
  }
  return folder / relative;
}

fs::path Project::ImagePath(const Image& image) const {
  return ResolveInside(paths.images_dir, image.name, paths.sparse_dir.string());
}

fs::path Project::MaskPath(const Image& image) const {
  if (paths.masks_dir.empty()) return {};
  // COLMAP's convention: the mask of "a/b.jpg" is masks/a/b.jpg.png.
  const fs::path mask = ResolveInside(paths.masks_dir, image.name + ".png", paths.sparse_dir.string());
  return IsFile(mask) ? mask : fs::path();
}

Project LoadProject(const ProjectOptions& options) {
  Project project;
  project.paths = ResolveProjectPaths(options);
  project.format = DetectColmapFormat(project.paths.sparse_dir);
  project.model = ReadReconstruction(project.paths.sparse_dir, project.format, &project.warnings);
  if (!project.paths.mesh_path.empty()) {
    project.mesh = ReadMesh(project.paths.mesh_path, &project.mesh_report);
  }
  return project;
}

std::vector<ImageFileStatus> CheckImageFiles(const Project& project) {
  std::vector<ImageFileStatus> statuses(project.model.images.size());
  // Decoding is the slow part and each image is independent; nothing throws out of the loop.
  tbb::parallel_for(size_t{0}, statuses.size(), [&](size_t i) {
    const Image& image = project.model.images[i];
    ImageFileStatus& status = statuses[i];
    status.image = &image;
    const fs::path path = project.ImagePath(image);
    if (!IsFile(path)) {
      status.state = ImageFileStatus::State::kMissing;
      status.message = InputError(path.string(), "image file not found (registered in the model as '" +
                                                     image.name + "')")
                           .what();
      return;
    }
    FloatImage photo;
    try {
      photo = ReadImageLinear(path, &status.wide);
      status.width = photo.width;
      status.height = photo.height;
    } catch (const InputError& e) {
      status.state = ImageFileStatus::State::kUnreadable;
      status.message = e.what();
      return;
    }
    const Camera& camera = project.model.CameraOf(image);
    if (static_cast<uint64_t>(status.width) != camera.width ||
        static_cast<uint64_t>(status.height) != camera.height) {
      status.state = ImageFileStatus::State::kWrongSize;
      status.message = InputError(path.string(), "image is " + std::to_string(status.width) + "x" +
                                                     std::to_string(status.height) +
                                                     "; its camera " + std::to_string(camera.camera_id) +
                                                     " expects " + std::to_string(camera.width) + "x" +
                                                     std::to_string(camera.height))
                           .what();
      return;
    }
    try {
      LoadValidity(project, image, photo);
    } catch (const InputError& e) {
      status.state = ImageFileStatus::State::kBadMask;
      status.message = e.what();
    }
  });
  return statuses;
}

std::vector<std::string> ProjectProblems(const Project& project,
                                         const std::vector<ImageFileStatus>& files) {
  std::vector<std::string> problems;
  if (project.model.images.empty()) {
    problems.push_back(InputError(project.paths.sparse_dir.string(),
                                  "the model has no registered images: nothing to render from")
                           .what());
  }
  for (const ImageFileStatus& status : files) {
    if (status.state != ImageFileStatus::State::kOk) problems.push_back(status.message);
  }
  return problems;
}

FloatImage LoadValidity(const Project& project, const Image& image, const FloatImage& photo_linear) {
  FloatImage validity(photo_linear.width, photo_linear.height, 1, 1.0f);
  const fs::path mask_path = project.MaskPath(image);
  if (!mask_path.empty()) {
    const FloatImage mask = ReadImageRaw1(mask_path);
    if (mask.width != photo_linear.width || mask.height != photo_linear.height) {
      throw InputError(mask_path.string(),
                       "mask is " + std::to_string(mask.width) + "x" + std::to_string(mask.height) +
                           "; expected the photograph's size " + std::to_string(photo_linear.width) +
                           "x" + std::to_string(photo_linear.height));
    }
    for (size_t i = 0; i < mask.data.size(); ++i) {
      if (mask.data[i] < 0.5f) validity.data[i] = 0.0f;
    }
  }
  if (photo_linear.channels >= 3) {
    // The reserved-blue test reads the photo's own 8-bit encoding (reserved_blue.h).
    const size_t count = static_cast<size_t>(photo_linear.width) * photo_linear.height;
    Image8 srgb(photo_linear.width, photo_linear.height, 3);
    for (size_t i = 0; i < count; ++i) {
      for (int c = 0; c < 3; ++c) {
        const float v = std::clamp(LinearToSrgb(photo_linear.data[i * photo_linear.channels + c]), 0.0f, 1.0f);
        srgb.data[3 * i + c] = static_cast<uint8_t>(std::lround(v * 255.0f));
      }
    }
    const std::vector<uint8_t> blue = ReservedBlueMask(srgb, IsLossyImageFile(project.ImagePath(image)));
    for (size_t i = 0; i < blue.size(); ++i) {
      if (blue[i]) validity.data[i] = 0.0f;
    }
  }
  return validity;
}

std::vector<uint8_t> LoadValidity8(const Project& project, const Image& image, const Image8& photo) {
  VDTM_CHECK(photo.channels == 3);
  const size_t count = static_cast<size_t>(photo.width) * photo.height;
  std::vector<uint8_t> validity;
  const auto invalidate = [&](size_t i) {
    if (validity.empty()) validity.assign(count, 1);
    validity[i] = 0;
  };
  const fs::path mask_path = project.MaskPath(image);
  if (!mask_path.empty()) {
    const FloatImage mask = ReadImageRaw1(mask_path);
    if (mask.width != photo.width || mask.height != photo.height) {
      throw InputError(mask_path.string(),
                       "mask is " + std::to_string(mask.width) + "x" + std::to_string(mask.height) +
                           "; expected the photograph's size " + std::to_string(photo.width) +
                           "x" + std::to_string(photo.height));
    }
    for (size_t i = 0; i < count; ++i) {
      if (mask.data[i] < 0.5f) invalidate(i);
    }
  }
  const std::vector<uint8_t> blue = ReservedBlueMask(photo, IsLossyImageFile(project.ImagePath(image)));
  for (size_t i = 0; i < blue.size(); ++i) {
    if (blue[i]) invalidate(i);
  }
  return validity;
}

}  // namespace vdtm
