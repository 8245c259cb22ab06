#include "relief/surface_error.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

#include "core/quantile.h"
#include "relief/stereo_view.h"
#include "render_io/project_render.h"
#include "render/rasterizer.h"

namespace vdtm {
namespace {

SurfaceErrorStats Stats(const std::vector<double>& world, const std::vector<double>& px) {
  SurfaceErrorStats s;
  s.pixels = world.size();
  s.median = Quantile(world, 0.5);
  s.p90 = Quantile(world, 0.9);
  s.median_px = Quantile(px, 0.5);
  s.p90_px = Quantile(px, 0.9);
  return s;
}

// The photo's validity at `size` (a pixel is valid when every photo pixel under it is).
cv::Mat ValidityAt(const Project& project, const Image& image, const cv::Size& size) {
  const ProjectPhoto photo = LoadProjectPhoto(project, image);
  if (photo.validity.empty()) return cv::Mat(size, CV_8U, cv::Scalar(1));
  const cv::Mat full(photo.photo.height, photo.photo.width, CV_8U, const_cast<uint8_t*>(photo.validity.data()));
  cv::Mat small;
  cv::resize(full, small, size, 0, 0, cv::INTER_AREA);
  return small;
}

}  // namespace

SurfaceErrorTable CompareWithTruth(const Project& project, const TriangleMesh& truth,
                                   const std::vector<const TriangleMesh*>& meshes, int max_size,
                                   const std::vector<uint8_t>& truth_faces) {
  const LocalFrame frame = LocalFrameFor(truth);
  const LocalMesh truth_local = LocalMesh::Make(truth, frame);
  std::vector<LocalMesh> locals;
  for (const TriangleMesh* m : meshes) locals.push_back(LocalMesh::Make(*m, frame));
  const size_t n = meshes.size();
  std::vector<std::vector<double>> world(n), px(n), relief_world(n), relief_px(n);
  for (const Image& image : project.model.images) {
    const PinholeIntrinsics full = IdealPinholeOf(project.model.CameraOf(image));
    const PinholeIntrinsics k = full.FitWithin(max_size);
    const ViewCamera camera = ViewCamera::Make(k, image.cam_from_world, frame);
    const GBuffer t = Rasterize(truth_local, camera, GBufferContents::kDepthAndFace);
    std::vector<GBuffer> g;
    for (const LocalMesh& m : locals) g.push_back(Rasterize(m, camera, GBufferContents::kDepthAndFace));
    const cv::Mat valid = ValidityAt(project, image, cv::Size(k.width, k.height));
    const double f_full = std::min(full.fx, full.fy);
    for (int y = 0; y < k.height; ++y) {
      for (int x = 0; x < k.width; ++x) {
        const size_t i = t.Index(x, y);
        if (!t.Covered(i) || valid.at<uint8_t>(y, x) == 0) continue;
        if (!truth_faces.empty() && !truth_faces[static_cast<size_t>(t.face_id[i])]) continue;
        if (std::any_of(g.begin(), g.end(), [i](const GBuffer& b) { return !b.Covered(i); })) continue;
        const double rx = (x + 0.5 - k.cx) / k.fx, ry = (y + 0.5 - k.cy) / k.fy;
        const double ray = std::sqrt(1.0 + rx * rx + ry * ry);
        const double zt = t.depth[i];
        const bool relief = std::abs(g[0].depth[i] - zt) * f_full / zt > 1.0;
        for (size_t m = 0; m < n; ++m) {
          const double dz = std::abs(g[m].depth[i] - zt);
          world[m].push_back(dz * ray);
          px[m].push_back(dz * f_full / zt);
          if (relief) {
            relief_world[m].push_back(dz * ray);
            relief_px[m].push_back(dz * f_full / zt);
          }
        }
      }
    }
  }
  SurfaceErrorTable table;
  for (size_t m = 0; m < n; ++m) {
    table.all.push_back(Stats(world[m], px[m]));
    table.relief.push_back(Stats(relief_world[m], relief_px[m]));
  }
  return table;
}

std::string SurfaceErrorTable::Describe(const std::vector<std::string>& names) const {
  std::string out =
      "| depth error vs truth | pixels | median | p90 | median px | p90 px |\n|---|---|---|---|---|---|\n";
  char line[256];
  const auto row = [&](const std::string& name, const SurfaceErrorStats& s) {
    std::snprintf(line, sizeof(line), "| %s | %zu | %.4g | %.4g | %.3g | %.3g |\n", name.c_str(), s.pixels,
                  s.median, s.p90, s.median_px, s.p90_px);
    out += line;
  };
  for (size_t m = 0; m < all.size(); ++m) row(names[m] + ", all", all[m]);
  for (size_t m = 0; m < relief.size(); ++m) row(names[m] + ", relief (proxy > 1 px off)", relief[m]);
  return out;
}

}  // namespace vdtm
