#include "render/undistortion_map.h"

#include <atomic>
#include <cmath>
#include <optional>

#include <glm/glm.hpp>

#include "core/parallel_rows.h"

namespace vdtm {
namespace {

// Where the pinhole pixel has no preimage: far enough outside that bilinear taps see only the
// constant border.
constexpr float kOutside = -16.0f;

// Does the model's inverse, which stays on the branch through the principal point, give the
// pinhole pixel's ray back from the photo pixel it projects to? Past a fold of a strong
// distortion (OPENCV k1 = -0.5 beyond r = 0.816) the projection lands on a photo pixel that
// shows another ray (a ghost).
bool InverseGivesBack(const Camera& camera, const glm::dvec3& ray, const glm::dvec2& pixel) {
  const std::optional<glm::dvec3> back = camera.CamFromImage(pixel);
  return back && std::hypot(back->x - ray.x, back->y - ray.y) <= 1e-6 * (1.0 + std::hypot(ray.x, ray.y));
}

// Where `map` (forward projections, kOutside where there is none) could hold a ghost: a cell of
// three neighbouring pixels whose projections turn the other way (a fold of the distortion),
// or a projected pixel beside one the model cannot project (the edge of its domain).
bool MayFold(const UndistortionMap& map) {
  const int w = map.pinhole.width, h = map.pinhole.height;
  std::atomic<bool> folds{false};
  ParallelRows(h, [&](int y) {
    const auto mapped = [&](size_t i) { return map.map_x[i] != kOutside; };
    for (int x = 0; x < w && !folds.load(std::memory_order_relaxed); ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const bool has_right = x + 1 < w, has_down = y + 1 < h;
      const size_t right = i + 1, down = i + static_cast<size_t>(w);
      if (!mapped(i)) {
        if ((has_right && mapped(right)) || (has_down && mapped(down))) folds = true;
        continue;
      }
      if ((has_right && !mapped(right)) || (has_down && !mapped(down))) {
        folds = true;
        continue;
      }
      if (!has_right || !has_down) continue;
      // x right, y down in both images: the cell keeps its orientation where the map does not
      // fold.
      const double ax = static_cast<double>(map.map_x[right]) - map.map_x[i];
      const double ay = static_cast<double>(map.map_y[right]) - map.map_y[i];
      const double bx = static_cast<double>(map.map_x[down]) - map.map_x[i];
      const double by = static_cast<double>(map.map_y[down]) - map.map_y[i];
      if (!(ax * by - ay * bx > 0.0)) folds = true;
    }
  });
  return folds;
}

}  // namespace

UndistortionMap UndistortionMap::Make(const Camera& camera, InverseCheck check) {
  UndistortionMap map;
  map.pinhole = IdealPinholeOf(camera);
  const PinholeIntrinsics& k = map.pinhole;
  const size_t pixels = static_cast<size_t>(k.width) * k.height;
  map.map_x.assign(pixels, kOutside);
  map.map_y.assign(pixels, kOutside);
  const auto ray_of = [&](int x, int y) {
    return glm::dvec3(((x + 0.5) - k.cx) / k.fx, ((y + 0.5) - k.cy) / k.fy, 1.0);
  };
  const auto project = [&](int x, int y) -> std::optional<glm::dvec2> {
    const std::optional<glm::dvec2> pixel = camera.ImageFromCam(ray_of(x, y));
    if (!pixel || !std::isfinite(pixel->x) || !std::isfinite(pixel->y)) return std::nullopt;
    return pixel;
  };
  // 1. Each pinhole pixel's ray projected into the photo.
  ParallelRows(k.height, [&](int y) {
    for (int x = 0; x < k.width; ++x) {
      const std::optional<glm::dvec2> pixel = project(x, y);
      if (!pixel) continue;
      const size_t i = static_cast<size_t>(y) * k.width + x;
      // cv::remap puts pixel centres at integer coordinates; COLMAP at +0.5.
      map.map_x[i] = static_cast<float>(pixel->x - 0.5);
      map.map_y[i] = static_cast<float>(pixel->y - 0.5);
    }
  });
  // 2. Ghosts dropped: each pixel kept only if the model's inverse gives its ray back. Inverting
  // is a Newton solve per pixel, so where no cell of the map folds and a lattice of pixels
  // (every 16th, and the frame's border) inverts, the map is kept as it is.
  if (check == InverseCheck::kWhereMapMayFold && !MayFold(map)) {
    std::atomic<bool> holds{true};
    ParallelRows(k.height, [&](int y) {
      const bool border_row = y == 0 || y == k.height - 1;
      if (!border_row && y % 16 != 0) return;
      for (int x = 0; x < k.width && holds.load(std::memory_order_relaxed); ++x) {
        if (!border_row && x % 16 != 0 && x != k.width - 1) continue;
        const std::optional<glm::dvec2> pixel = project(x, y);
        if (pixel && !InverseGivesBack(camera, ray_of(x, y), *pixel)) holds = false;
      }
    });
    for (int y = 0; y < k.height && holds; ++y) {  // the left and right columns
      for (int x : {0, k.width - 1}) {
        const std::optional<glm::dvec2> pixel = project(x, y);
        if (pixel && !InverseGivesBack(camera, ray_of(x, y), *pixel)) holds = false;
      }
    }
    if (holds) return map;
  }
  ParallelRows(k.height, [&](int y) {
    for (int x = 0; x < k.width; ++x) {
      const size_t i = static_cast<size_t>(y) * k.width + x;
      if (map.map_x[i] == kOutside) continue;
      const std::optional<glm::dvec2> pixel = project(x, y);
      if (!pixel || !InverseGivesBack(camera, ray_of(x, y), *pixel)) {
        map.map_x[i] = map.map_y[i] = kOutside;
      }
    }
  });
  return map;
}

}  // namespace vdtm
