#include "render/project_render.h"

#include <algorithm>
#include <cmath>
#include <exception>

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "importers/image_io.h"
#include "render/camera_warp.h"

namespace vdtm {

ProjectPhotos LoadProjectPhotos(const Project& project, const std::vector<std::string>& exclude) {
  const Reconstruction& model = project.model;
  ProjectPhotos loaded;
  for (const Image& image : model.images) {
    if (std::find(exclude.begin(), exclude.end(), image.name) == exclude.end()) {
      loaded.images.push_back(&image);
    }
  }
  const size_t n = loaded.images.size();
  loaded.photos.resize(n);
  loaded.validity.resize(n);
  std::vector<std::exception_ptr> errors(n);
  // Exceptions are caught inside the parallel region and rethrown after it, first one first.
  tbb::parallel_for(size_t{0}, n, [&](size_t i) {
    try {
      const Image& image = *loaded.images[i];
      const Camera& camera = model.CameraOf(image);
      const std::filesystem::path path = project.ImagePath(image);
      FloatImage& photo = loaded.photos[i];
      photo = ReadImageLinear(path);
      if (photo.width != static_cast<int>(camera.width) ||
          photo.height != static_cast<int>(camera.height)) {
        throw InputError(path.string(), "photo is " + std::to_string(photo.width) + "x" +
                                            std::to_string(photo.height) + "; its camera " +
                                            std::to_string(camera.camera_id) + " is " +
                                            std::to_string(camera.width) + "x" +
                                            std::to_string(camera.height));
      }
      loaded.validity[i] = LoadValidity(project, image, photo);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return loaded;
}

std::vector<Renderer::SourceInput> ProjectPhotos::Inputs(const Reconstruction& model) const {
  std::vector<Renderer::SourceInput> inputs;
  for (size_t i = 0; i < images.size(); ++i) {
    inputs.push_back({images[i]->name, &model.CameraOf(*images[i]), images[i]->cam_from_world,
                      &photos[i], &validity[i]});
  }
  return inputs;
}

std::vector<std::string> AddProjectSources(const Project& project,
                                           const std::vector<std::string>& exclude,
                                           Renderer* renderer) {
  const ProjectPhotos loaded = LoadProjectPhotos(project, exclude);
  renderer->AddSources(loaded.Inputs(project.model));
  std::vector<std::string> names;
  for (const Image* image : loaded.images) names.push_back(image->name);
  return names;
}

ViewRender RenderCameraView(const Renderer& renderer, const Camera& camera,
                            const Rigid3d& cam_from_world, int width, int height,
                            const std::vector<bool>& enabled) {
  ViewRender out;
  const PinholeIntrinsics k = IdealPinholeOf(camera);
  if (width <= 0 || height <= 0) {
    width = k.width;
    height = k.height;
  }
  if (IsPinholeModel(camera)) {
    out.result = renderer.Render(k.Resized(width, height), cam_from_world, enabled);
    out.rgba = out.result.color;
    return out;
  }
  // A distorted camera at another size: its focal length(s) and principal point scale with the
  // image, the distortion (defined on normalised coordinates) stays, so the resampling is exact
  // at the output size. Unequal x/y scales are taken by the focal lengths of two-focal models;
  // single-focal models are rendered at the camera's size and resized.
  Camera sized = camera;
  const double sx = static_cast<double>(width) / k.width, sy = static_cast<double>(height) / k.height;
  const bool single_focal = CameraModelHasSingleFocal(camera.model);
  if (!single_focal || std::abs(sx - sy) < 1e-9) {
    if (single_focal) {
      sized.params[0] *= sx;
      sized.params[1] *= sx;
      sized.params[2] *= sy;
    } else {
      sized.params[0] *= sx;
      sized.params[1] *= sy;
      sized.params[2] *= sx;
      sized.params[3] *= sy;
    }
    sized.width = static_cast<uint64_t>(width);
    sized.height = static_cast<uint64_t>(height);
  }
  const DistortedOutputPlan plan = PlanDistortedOutput(sized);
  out.result = renderer.Render(plan.canvas, cam_from_world, enabled);
  out.rgba = ResampleToCamera(out.result.color, plan);
  if (width != plan.width || height != plan.height) {
    FloatImage resized(width, height, 4);
    const cv::Mat src(plan.height, plan.width, CV_32FC4, out.rgba.data.data());
    cv::Mat dst(height, width, CV_32FC4, resized.data.data());
    cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_AREA);
    out.rgba = std::move(resized);
  }
  return out;
}

}  // namespace vdtm
