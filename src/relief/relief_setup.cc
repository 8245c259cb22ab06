#include "relief/relief_setup.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "core/quantile.h"

namespace vdtm {
namespace {

// The pixel of a local point in a level's camera, and its depth; false behind the camera.
bool ProjectPoint(const StereoLevel& level, const glm::vec3& p, float* u, float* v, float* z) {
  const glm::vec3 q = level.camera.CamFromLocal(p);
  if (!(q.z > 0.0f)) return false;
  const PinholeIntrinsics& k = level.camera.intrinsics;
  *u = static_cast<float>(k.fx * q.x / q.z + k.cx);
  *v = static_cast<float>(k.fy * q.y / q.z + k.cy);
  *z = q.z;
  return true;
}

}  // namespace

ReliefBandEstimate ReliefBand(const Reconstruction& model, const std::vector<StereoView>& views,
                              const LocalFrame& frame) {
  std::vector<int> view_of_image;
  for (size_t k = 0; k < views.size(); ++k) {
    const uint32_t id = views[k].image->image_id;
    if (view_of_image.size() <= id) view_of_image.resize(id + 1, -1);
    view_of_image[id] = static_cast<int>(k);
  }
  std::vector<double> offsets;
  for (const Point3D& point : model.points3D) {
    if (point.track.size() < 2) continue;
    const glm::vec3 p = frame.ToLocal(point.xyz);
    for (const TrackElement& t : point.track) {
      if (t.image_id >= view_of_image.size() || view_of_image[t.image_id] < 0) continue;
      const StereoLevel& level = views[static_cast<size_t>(view_of_image[t.image_id])].levels.back();
      float u, v, z, proxy_z;
      if (!ProjectPoint(level, p, &u, &v, &z) || !LookupNearest(level.proxy_depth, u, v, &proxy_z)) continue;
      if (!std::isfinite(proxy_z)) continue;
      const double s = std::abs(std::log(static_cast<double>(z) / proxy_z));
      if (s < std::log(2.0)) offsets.push_back(s);
    }
  }
  ReliefBandEstimate estimate;
  estimate.observations = offsets.size();
  if (offsets.empty()) {
    estimate.band = 0.05;
    return estimate;
  }
  estimate.band = std::clamp(2.0 * Quantile(std::move(offsets), 0.95), 0.01, 0.2);
  return estimate;
}

std::vector<int> SelectNeighbours(const std::vector<StereoView>& views, int key, int count) {
  const StereoLevel& k = views[static_cast<size_t>(key)].levels.back();
  std::vector<float> depths;
  for (int y = 0; y < k.proxy_depth.rows; ++y) {
    for (int x = 0; x < k.proxy_depth.cols; ++x) {
      const float z = k.proxy_depth.at<float>(y, x);
      if (std::isfinite(z)) depths.push_back(z);
    }
  }
  if (depths.empty()) return {};
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const glm::vec3 middle = k.camera.LocalFromCam(glm::vec3(0.0f, 0.0f, depths[depths.size() / 2]));
  const glm::vec3 to_key = glm::normalize(k.camera.center - middle);
  std::vector<std::pair<double, int>> ranked;
  for (size_t j = 0; j < views.size(); ++j) {
    if (static_cast<int>(j) == key) continue;
    const StereoLevel& n = views[j].levels.back();
    float u, v, z;
    if (!ProjectPoint(n, middle, &u, &v, &z)) continue;
    if (u < 0 || v < 0 || u >= n.proxy_depth.cols || v >= n.proxy_depth.rows) continue;
    const double cos_angle = glm::dot(to_key, glm::normalize(n.camera.center - middle));
    const double angle = std::acos(std::clamp(cos_angle, -1.0, 1.0)) * 180.0 / M_PI;
    if (angle < 2.0 || angle > 40.0) continue;
    ranked.emplace_back(std::abs(angle - 10.0), static_cast<int>(j));
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<int> out;
  for (size_t i = 0; i < ranked.size() && static_cast<int>(i) < count; ++i) out.push_back(ranked[i].second);
  return out;
}

std::vector<double> FaceFootprints(const TriangleMesh& proxy, const std::vector<StereoView>& views,
                                   const LocalFrame& frame) {
  std::vector<double> footprint(proxy.faces.size(), std::numeric_limits<double>::infinity());
  tbb::parallel_for(size_t{0}, proxy.faces.size(), [&](size_t f) {
    const glm::vec3 a = frame.ToLocal(proxy.vertices[proxy.faces[f][0]]);
    const glm::vec3 b = frame.ToLocal(proxy.vertices[proxy.faces[f][1]]);
    const glm::vec3 c = frame.ToLocal(proxy.vertices[proxy.faces[f][2]]);
    constexpr int kGrid = 4;
    for (int i = 0; i <= kGrid; ++i) {
      for (int j = 0; i + j <= kGrid; ++j) {
        const glm::vec3 p = a + (b - a) * (float(i) / kGrid) + (c - a) * (float(j) / kGrid);
        for (const StereoView& view : views) {
          const StereoLevel& level = view.levels[0];
          float u, v, z;
          if (!ProjectPoint(level, p, &u, &v, &z)) continue;
          if (u < 0 || v < 0 || u >= level.grey.cols || v >= level.grey.rows) continue;
          const PinholeIntrinsics& k = level.camera.intrinsics;
          footprint[f] = std::min(footprint[f], z / std::min(k.fx, k.fy));
        }
      }
    }
  });
  return footprint;
}

}  // namespace vdtm
