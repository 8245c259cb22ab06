#include "relief/stereo_view.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <utility>

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "render_io/project_render.h"
#include "render/source_view.h"

namespace vdtm {
namespace {

// The photo's ideal pinhole image as grey and validity at full size.
// Releases the photo's pixels.
void PinholeGrey(const Project& project, ProjectPhoto* loaded, cv::Mat* grey, cv::Mat* valid) {
  const ProjectPhoto photo = std::move(*loaded);
  const Camera& camera = project.model.CameraOf(*photo.image);
  const cv::Mat rgb(photo.photo.height, photo.photo.width, CV_8UC(photo.photo.channels),
                    const_cast<uint8_t*>(photo.photo.data.data()));
  cv::Mat grey8;
  cv::cvtColor(rgb, grey8, photo.photo.channels == 4 ? cv::COLOR_RGBA2GRAY : cv::COLOR_RGB2GRAY);
  cv::Mat valid8(grey8.size(), CV_8U, cv::Scalar(1));
  if (!photo.validity.empty()) {
    valid8 = cv::Mat(grey8.size(), CV_8U, const_cast<uint8_t*>(photo.validity.data())).clone();
  }
  if (!IsPinholeModel(camera)) {
    const UndistortionMap map = UndistortionMap::Make(camera);
    const cv::Mat mx(map.pinhole.height, map.pinhole.width, CV_32F, const_cast<float*>(map.map_x.data()));
    const cv::Mat my(map.pinhole.height, map.pinhole.width, CV_32F, const_cast<float*>(map.map_y.data()));
    cv::Mat g, v;
    cv::remap(grey8, g, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::remap(valid8, v, mx, my, cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
    grey8 = g;
    valid8 = v;
  }
  grey8.convertTo(*grey, CV_32F, 1.0 / 255.0);
  *valid = valid8;
}

PinholeIntrinsics LevelIntrinsics(const PinholeIntrinsics& k, int level, const cv::Size& size) {
  const double s = std::ldexp(1.0, -level);
  PinholeIntrinsics out = k;
  out.fx *= s;
  out.fy *= s;
  out.cx *= s;
  out.cy *= s;
  out.width = size.width;
  out.height = size.height;
  return out;
}

// Halves validity: a texel is valid only when every full-size pixel under it is.
cv::Mat HalveValid(const cv::Mat& valid, const cv::Size& size) {
  cv::Mat eroded, out;
  cv::erode(valid, eroded, cv::Mat::ones(2, 2, CV_8U), cv::Point(0, 0), 1, cv::BORDER_REPLICATE);
  cv::resize(eroded, out, size, 0, 0, cv::INTER_NEAREST);
  return out;
}

StereoView LoadOne(const Project& project, ProjectPhoto* photo, const LocalMesh& mesh,
                   const LocalFrame& frame, int max_size, int levels) {
  const Image& image = *photo->image;
  cv::Mat grey, valid;
  PinholeGrey(project, photo, &grey, &valid);
  const PinholeIntrinsics k = IdealPinholeOf(project.model.CameraOf(image));
  const int finest = FinestStereoLevel(grey.cols, grey.rows, max_size);
  StereoView view;
  view.image = &image;
  for (int l = 0; l < finest + levels; ++l) {
    if (l > 0) {
      cv::Mat g;
      cv::pyrDown(grey, g);
      valid = HalveValid(valid, g.size());
      grey = g;
    }
    if (l < finest) continue;
    StereoLevel level;
    level.camera = ViewCamera::Make(LevelIntrinsics(k, l, grey.size()), image.cam_from_world, frame);
    level.grey = grey.clone();
    level.valid = valid.clone();
    const GBuffer depth = Rasterize(mesh, level.camera, GBufferContents::kDepthAndFace);
    level.proxy_depth = cv::Mat(depth.height, depth.width, CV_32F);
    std::copy(depth.depth.begin(), depth.depth.end(), level.proxy_depth.ptr<float>());
    view.levels.push_back(std::move(level));
  }
  return view;
}

}  // namespace

int FinestStereoLevel(int width, int height, int max_size) {
  int level = 0;
  while (std::max(width, height) > max_size && std::max(width, height) > 1) {
    width = (width + 1) / 2;
    height = (height + 1) / 2;
    ++level;
  }
  return level;
}

std::vector<StereoShell> MakeStereoShells(const Project& project, const LocalMesh& mesh, const LocalFrame& frame,
                                          int max_size, int levels) {
  const std::vector<Image>& images = project.model.images;
  std::vector<StereoShell> shells(images.size());
  tbb::parallel_for(size_t{0}, images.size(), [&](size_t i) {
    StereoShell& shell = shells[i];
    shell.image = &images[i];
    const PinholeIntrinsics k = IdealPinholeOf(project.model.CameraOf(images[i]));
    shell.photo_pixels = static_cast<size_t>(k.width) * k.height;
    // The sizes pyrDown gives (LoadOne): each level rounds up the halves of the one before.
    cv::Size size(k.width, k.height);
    const int finest = FinestStereoLevel(size.width, size.height, max_size);
    for (int l = 0; l < finest + levels; ++l) {
      if (l > 0) size = cv::Size((size.width + 1) / 2, (size.height + 1) / 2);
      if (l >= finest) shell.cameras.push_back(ViewCamera::Make(LevelIntrinsics(k, l, size), images[i].cam_from_world, frame));
    }
    const GBuffer depth = Rasterize(mesh, shell.cameras.back(), GBufferContents::kDepthAndFace);
    std::vector<float> depths;
    for (float z : depth.depth) {
      if (std::isfinite(z)) depths.push_back(z);
    }
    if (depths.empty()) return;
    std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
    shell.middle = shell.cameras.back().LocalFromCam(glm::vec3(0.0f, 0.0f, depths[depths.size() / 2]));
    shell.has_middle = true;
  });
  return shells;
}

size_t StereoShell::PyramidBytes() const {
  size_t bytes = 0;
  for (const ViewCamera& c : cameras) bytes += 9 * static_cast<size_t>(c.intrinsics.width) * c.intrinsics.height;
  return bytes;
}

size_t StereoViewBytes(const StereoView& view) {
  size_t bytes = 0;
  for (const StereoLevel& l : view.levels) {
    bytes += l.grey.total() * l.grey.elemSize() + l.valid.total() * l.valid.elemSize() +
             l.proxy_depth.total() * l.proxy_depth.elemSize();
  }
  return bytes;
}

std::vector<StereoView> LoadStereoViews(const Project& project, const std::vector<int>& photos,
                                        const LocalMesh& mesh, const LocalFrame& frame, int max_size, int levels,
                                        int concurrency) {
  // One photo at a time per thread, decoded, reduced to its pyramid and let go. Exceptions are
  // caught inside the parallel region and rethrown after it, first one first.
  const std::vector<Image>& images = project.model.images;
  std::vector<StereoView> views(photos.size());
  std::vector<std::exception_ptr> errors(photos.size());
  tbb::task_arena arena(std::max(1, concurrency));
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, photos.size(), [&](size_t i) {
      try {
        ProjectPhoto photo = LoadProjectPhoto(project, images[static_cast<size_t>(photos[i])]);
        views[i] = LoadOne(project, &photo, mesh, frame, max_size, levels);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    });
  });
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return views;
}

}  // namespace vdtm
