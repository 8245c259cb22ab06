#include "render/camera_warp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/image_cv.h"

namespace vdtm {

DistortedOutputPlan PlanDistortedOutput(const Camera& camera) {
  DistortedOutputPlan plan;
  const PinholeIntrinsics k = IdealPinholeOf(camera);
  plan.width = k.width;
  plan.height = k.height;
  const size_t pixels = static_cast<size_t>(k.width) * k.height;
  std::vector<double> px(pixels, std::numeric_limits<double>::quiet_NaN()), py = px;
  tbb::parallel_for(tbb::blocked_range<int>(0, k.height), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) {
      for (int x = 0; x < k.width; ++x) {
        const std::optional<glm::dvec3> ray = camera.CamFromImage({x + 0.5, y + 0.5});
        if (!ray || !(ray->z > 0.0)) continue;
        const size_t i = static_cast<size_t>(y) * k.width + x;
        px[i] = k.fx * ray->x / ray->z + k.cx;
        py[i] = k.fy * ray->y / ray->z + k.cy;
      }
    }
  });
  // Canvas bounds: the rays' extent, clamped to 3x the frame around it.
  double min_x = 0.0, max_x = k.width, min_y = 0.0, max_y = k.height;
  for (size_t i = 0; i < pixels; ++i) {
    if (!std::isfinite(px[i]) || !std::isfinite(py[i])) continue;
    min_x = std::min(min_x, px[i]);
    max_x = std::max(max_x, px[i]);
    min_y = std::min(min_y, py[i]);
    max_y = std::max(max_y, py[i]);
  }
  min_x = std::max(min_x, -1.0 * k.width);
  max_x = std::min(max_x, 2.0 * k.width);
  min_y = std::max(min_y, -1.0 * k.height);
  max_y = std::min(max_y, 2.0 * k.height);
  const double shift_x = std::floor(min_x) - 1.0, shift_y = std::floor(min_y) - 1.0;
  plan.canvas = k;
  plan.canvas.cx -= shift_x;
  plan.canvas.cy -= shift_y;
  plan.canvas.width = static_cast<int>(std::ceil(max_x) - shift_x) + 1;
  plan.canvas.height = static_cast<int>(std::ceil(max_y) - shift_y) + 1;
  plan.map_x.assign(pixels, -16.0f);
  plan.map_y.assign(pixels, -16.0f);
  for (size_t i = 0; i < pixels; ++i) {
    if (!std::isfinite(px[i]) || !std::isfinite(py[i])) continue;
    plan.map_x[i] = static_cast<float>(px[i] - shift_x - 0.5);
    plan.map_y[i] = static_cast<float>(py[i] - shift_y - 0.5);
  }
  return plan;
}

FloatImage ResampleToCamera(const FloatImage& canvas_image, const DistortedOutputPlan& plan) {
  VDTM_CHECK(canvas_image.width == plan.canvas.width && canvas_image.height == plan.canvas.height);
  VDTM_CHECK(canvas_image.channels >= 1 && canvas_image.channels <= 4);
  const cv::Mat map_x = MatView(plan.map_x, plan.width, plan.height);
  const cv::Mat map_y = MatView(plan.map_y, plan.width, plan.height);
  FloatImage out(plan.width, plan.height, canvas_image.channels);
  cv::Mat dst = MatView(out);
  cv::remap(MatView(canvas_image), dst, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar::all(0));
  VDTM_CHECK(dst.data == reinterpret_cast<uchar*>(out.data.data()));
  return out;
}

}  // namespace vdtm
