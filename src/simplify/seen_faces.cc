#include "simplify/seen_faces.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "render/rasterizer.h"
#include "render/view_geometry.h"

namespace vdtm {
namespace {

// Incidence factor of the depth test capped here: grazing faces (tan 20 = 87 degrees) would
// otherwise accept any depth.
constexpr double kMaxTanIncidence = 20.0;

// True when `point` (local frame) agrees with the depth map `g` of `camera` within the
// tolerance at its texel or one of the 8 around it.
bool AgreesWithDepthMap(const glm::vec3& point, const glm::vec3& normal, const ViewCamera& camera,
                        const GBuffer& g, double tolerance_pixels) {
  const glm::vec3 in_cam = camera.CamFromLocal(point);
  if (!(in_cam.z > 0.0f)) return false;
  const PinholeIntrinsics& k = camera.intrinsics;
  const double u = k.fx * in_cam.x / in_cam.z + k.cx, v = k.fy * in_cam.y / in_cam.z + k.cy;
  if (!(u >= 0.0 && v >= 0.0 && u < g.width && v < g.height)) return false;
  const glm::vec3 ray = glm::normalize(point - camera.center);
  const double cosine = std::abs(glm::dot(normal, ray));
  const double tangent =
      cosine > 0.0 ? std::min(kMaxTanIncidence, std::sqrt(std::max(0.0, 1.0 - cosine * cosine)) / cosine)
                   : kMaxTanIncidence;
  const double tolerance =
      in_cam.z * tolerance_pixels / std::min(k.fx, k.fy) * (1.0 + tangent);
  const int x0 = static_cast<int>(u), y0 = static_cast<int>(v);
  for (int y = std::max(0, y0 - 1); y <= std::min(g.height - 1, y0 + 1); ++y) {
    for (int x = std::max(0, x0 - 1); x <= std::min(g.width - 1, x0 + 1); ++x) {
      const float depth = g.depth[g.Index(x, y)];
      if (std::isfinite(depth) && std::abs(depth - in_cam.z) <= tolerance) return true;
    }
  }
  return false;
}

}  // namespace

SeenFaces FindSeenFaces(const TriangleMesh& mesh, const Reconstruction& model,
                        const SeenFacesOptions& options) {
  SeenFaces out;
  out.seen.assign(mesh.faces.size(), 0);
  out.pixel_footprint = std::numeric_limits<double>::infinity();
  if (mesh.faces.empty()) return out;
  const LocalFrame frame = LocalFrameFor(mesh);
  const LocalMesh local = LocalMesh::Make(mesh, frame);
  GBuffer g;
  for (const Image& image : model.images) {
    const Camera& camera = model.CameraOf(image);
    const PinholeIntrinsics full = IdealPinholeOf(camera);
    const ViewCamera view =
        ViewCamera::Make(full.FitWithin(options.max_dimension), image.cam_from_world, frame);
    Rasterize(local, view, GBufferContents::kDepthAndFace, &g);
    float nearest = std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < g.face_id.size(); ++i) {
      if (!g.Covered(i)) continue;
      out.seen[static_cast<size_t>(g.face_id[i])] = 1;
      nearest = std::min(nearest, g.depth[i]);
    }
    if (std::isfinite(nearest)) {
      out.pixel_footprint = std::min(out.pixel_footprint, nearest / std::min(full.fx, full.fy));
    }
    // Each face is written by one task only.
    tbb::parallel_for(size_t{0}, local.faces.size(), [&](size_t f) {
      if (out.seen[f]) return;
      const glm::vec3& normal = local.face_normals[f];
      if (normal == glm::vec3(0.0f)) return;
      const auto& face = local.faces[f];
      const glm::vec3 corners[3] = {local.vertices[face[0]], local.vertices[face[1]],
                                    local.vertices[face[2]]};
      const glm::vec3 centroid = (corners[0] + corners[1] + corners[2]) / 3.0f;
      for (const glm::vec3& p : {centroid, corners[0], corners[1], corners[2]}) {
        if (AgreesWithDepthMap(p, normal, view, g, options.depth_tolerance_pixels)) {
          out.seen[f] = 1;
          return;
        }
      }
    });
  }
  out.seen_count = static_cast<size_t>(std::count(out.seen.begin(), out.seen.end(), uint8_t{1}));
  return out;
}

TriangleMesh KeepFaces(const TriangleMesh& mesh, const std::vector<uint8_t>& keep) {
  constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> remap(mesh.vertices.size(), kUnused);
  TriangleMesh out;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!keep[f]) continue;
    std::array<uint32_t, 3> face = mesh.faces[f];
    for (uint32_t& v : face) {
      if (remap[v] == kUnused) {
        remap[v] = static_cast<uint32_t>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[v]);
      }
      v = remap[v];
    }
    out.faces.push_back(face);
  }
  return out;
}

}  // namespace vdtm
