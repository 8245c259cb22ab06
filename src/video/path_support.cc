#include "video/path_support.h"

#include <algorithm>
#include <cmath>

#include "core/numbers.h"
#include "core/statistics.h"
#include "render/rasterizer.h"

namespace vdtm {
namespace {

// Photos measured for the reference, evenly spread over the capture: the median of this many is
// as good as the median of all.
constexpr size_t kReferencePhotos = 64;

}  // namespace

PathSupport MeasurePathSupport(const Renderer& renderer, const Reconstruction& model,
                               const CameraPath& path, int frame_count, const std::vector<int>& frames,
                               int width, int height, const PathSupportOptions& options) {
  PathSupport result;
  std::vector<double> photo_fractions;
  const size_t stride = std::max<size_t>(1, model.images.size() / kReferencePhotos);
  for (size_t i = 0; i < model.images.size(); i += stride) {
    const Image& image = model.images[i];
    const Camera* camera = model.FindCamera(image.camera_id);
    if (camera == nullptr) continue;
    const PinholeIntrinsics k = IdealPinholeOf(*camera).FitWithin(options.support.max_side);
    const GBuffer g = Rasterize(renderer.mesh(), ViewCamera::Make(k, image.cam_from_world, renderer.frame()),
                                GBufferContents::kDepthAndFace);
    photo_fractions.push_back(static_cast<double>(g.CoveredCount()) / (static_cast<double>(g.width) * g.height));
  }
  result.reference_proxy_fraction = UpperMedian(photo_fractions);
  std::vector<double> seen;
  for (int frame : frames) {
    const PathPose pose = path.Frame(frame, frame_count);
    const ViewSupport support =
        MeasureViewSupport(renderer, FrameIntrinsics(pose, width, height), pose.cam_from_world, options.support);
    seen.push_back(support.seen_fraction);
    result.worst_seen_fraction = std::min(result.worst_seen_fraction, support.seen_fraction);
    if (support.seen_fraction < options.min_seen_fraction ||
        support.proxy_fraction < options.min_proxy_ratio * result.reference_proxy_fraction) {
      result.unsupported.push_back(frame);
    }
  }
  if (!seen.empty()) result.median_seen_fraction = UpperMedian(seen);
  std::sort(result.unsupported.begin(), result.unsupported.end());
  return result;
}

}  // namespace vdtm
