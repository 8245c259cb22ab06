#include "relief/relief_setup.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "core/quantile.h"

namespace vdtm {
namespace {

// The pixel of a local point in a level's camera, and its depth; false behind the camera.
bool ProjectPoint(const ViewCamera& camera, const glm::vec3& p, float* u, float* v, float* z) {
  const glm::vec3 q = camera.CamFromLocal(p);
  if (!(q.z > 0.0f)) return false;
  const PinholeIntrinsics& k = camera.intrinsics;
  *u = static_cast<float>(k.fx * q.x / q.z + k.cx);
  *v = static_cast<float>(k.fy * q.y / q.z + k.cy);
  *z = q.z;
  return true;
}

}  // namespace

ReliefBandEstimate ReliefBand(const Reconstruction& model, const std::vector<StereoShell>& shells,
                              const LocalMesh& mesh, const LocalFrame& frame) {
  std::vector<int> view_of_image;
  for (size_t k = 0; k < shells.size(); ++k) {
    const uint32_t id = shells[k].image->image_id;
    if (view_of_image.size() <= id) view_of_image.resize(id + 1, -1);
    view_of_image[id] = static_cast<int>(k);
  }
  // The points each photo observed (once per track element), so that each photo's proxy depth
  // is rasterised once and dropped.
  std::vector<std::vector<uint32_t>> observed(shells.size());
  for (size_t i = 0; i < model.points3D.size(); ++i) {
    if (model.points3D[i].track.size() < 2) continue;
    for (const TrackElement& t : model.points3D[i].track) {
      if (t.image_id >= view_of_image.size() || view_of_image[t.image_id] < 0) continue;
      observed[static_cast<size_t>(view_of_image[t.image_id])].push_back(static_cast<uint32_t>(i));
    }
  }
  std::vector<std::vector<double>> per_photo(shells.size());
  tbb::parallel_for(size_t{0}, shells.size(), [&](size_t k) {
    if (observed[k].empty()) return;
    const ViewCamera& camera = shells[k].cameras.back();
    const GBuffer depth = Rasterize(mesh, camera, GBufferContents::kDepthAndFace);
    const cv::Mat proxy_depth(depth.height, depth.width, CV_32F, const_cast<float*>(depth.depth.data()));
    for (uint32_t i : observed[k]) {
      const glm::vec3 p = frame.ToLocal(model.points3D[i].xyz);
      float u, v, z, proxy_z;
      if (!ProjectPoint(camera, p, &u, &v, &z) || !LookupNearest(proxy_depth, u, v, &proxy_z)) continue;
      if (!std::isfinite(proxy_z)) continue;
      const double s = std::abs(std::log(static_cast<double>(z) / proxy_z));
      if (s < std::log(2.0)) per_photo[k].push_back(s);
    }
  });
  std::vector<double> offsets;
  for (const std::vector<double>& o : per_photo) offsets.insert(offsets.end(), o.begin(), o.end());
  ReliefBandEstimate estimate;
  estimate.observations = offsets.size();
  if (offsets.empty()) {
    estimate.band = 0.05;
    return estimate;
  }
  estimate.band = std::clamp(2.0 * Quantile(std::move(offsets), 0.95), 0.01, 0.2);
  return estimate;
}

std::vector<int> SelectNeighbours(const std::vector<StereoShell>& shells, int key, int count) {
  const StereoShell& k = shells[static_cast<size_t>(key)];
  if (!k.has_middle) return {};
  const glm::vec3 middle = k.middle;
  const glm::vec3 to_key = glm::normalize(k.cameras.back().center - middle);
  std::vector<std::pair<double, int>> ranked;
  for (size_t j = 0; j < shells.size(); ++j) {
    if (static_cast<int>(j) == key) continue;
    const ViewCamera& n = shells[j].cameras.back();
    float u, v, z;
    if (!ProjectPoint(n, middle, &u, &v, &z)) continue;
    if (u < 0 || v < 0 || u >= n.intrinsics.width || v >= n.intrinsics.height) continue;
    const double cos_angle = glm::dot(to_key, glm::normalize(n.center - middle));
    const double angle = std::acos(std::clamp(cos_angle, -1.0, 1.0)) * 180.0 / M_PI;
    if (angle < 2.0 || angle > 40.0) continue;
    ranked.emplace_back(std::abs(angle - 10.0), static_cast<int>(j));
  }
  std::sort(ranked.begin(), ranked.end());
  std::vector<int> out;
  for (size_t i = 0; i < ranked.size() && static_cast<int>(i) < count; ++i) out.push_back(ranked[i].second);
  return out;
}

std::vector<double> FaceFootprints(const TriangleMesh& proxy, const std::vector<StereoShell>& shells,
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
        for (const StereoShell& shell : shells) {
          const ViewCamera& camera = shell.cameras[0];
          float u, v, z;
          if (!ProjectPoint(camera, p, &u, &v, &z)) continue;
          if (u < 0 || v < 0 || u >= camera.intrinsics.width || v >= camera.intrinsics.height) continue;
          const PinholeIntrinsics& k = camera.intrinsics;
          footprint[f] = std::min(footprint[f], z / std::min(k.fx, k.fy));
        }
      }
    }
  });
  return footprint;
}

}  // namespace vdtm
