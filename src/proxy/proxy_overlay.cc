#include "proxy/proxy_overlay.h"

#include <cmath>
#include <limits>

#include <tbb/parallel_for.h>

#include "core/error.h"

namespace vdtm {
namespace {

glm::dvec3 Tint(int index) {
  static const glm::dvec3 kColours[] = {{1, 0.2, 0.2}, {0.2, 0.9, 0.2}, {0.2, 0.4, 1},  {1, 0.9, 0.1},
                                        {1, 0.3, 1},   {0.1, 0.9, 0.9}, {1, 0.6, 0.1}, {0.6, 0.3, 1}};
  return kColours[index % 8];
}

}  // namespace

FloatImage OverlayProxy(const FloatImage& photo, const Camera& camera, const Rigid3d& cam_from_world,
                        const std::vector<ProxyPrimitive>& primitives) {
  VDTM_CHECK(photo.channels == 3 && photo.width == static_cast<int>(camera.width) &&
             photo.height == static_cast<int>(camera.height));
  struct Surface {
    Rectangle rect;  // in the camera frame
    int primitive;
  };
  std::vector<Surface> surfaces;
  const glm::dmat3 rotation = cam_from_world.RotationMatrix();
  for (size_t j = 0; j < primitives.size(); ++j) {
    for (const Rectangle& r : primitives[j].Surfaces()) {
      Rectangle in_cam = r;
      in_cam.center = cam_from_world * r.center;
      in_cam.u = rotation * r.u;
      in_cam.v = rotation * r.v;
      surfaces.push_back({in_cam, static_cast<int>(j)});
    }
  }
  const int width = photo.width, height = photo.height;
  std::vector<int> hit(static_cast<size_t>(width) * height, -1);
  tbb::parallel_for(0, height, [&](int y) {
    for (int x = 0; x < width; ++x) {
      const std::optional<glm::dvec3> ray = camera.CamFromImage({x + 0.5, y + 0.5});
      if (!ray) continue;
      double nearest = std::numeric_limits<double>::infinity();
      for (const Surface& s : surfaces) {
        const glm::dvec3 n = s.rect.Normal();
        const double denominator = glm::dot(n, *ray);
        if (std::abs(denominator) < 1e-12) continue;
        const double t = glm::dot(n, s.rect.center) / denominator;
        if (t <= 0.0 || t >= nearest) continue;
        const glm::dvec3 d = t * *ray - s.rect.center;
        if (std::abs(glm::dot(d, s.rect.u)) > s.rect.half_size.x || std::abs(glm::dot(d, s.rect.v)) > s.rect.half_size.y)
          continue;
        nearest = t;
        hit[static_cast<size_t>(y) * width + x] = s.primitive;
      }
    }
  });
  FloatImage out = photo;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const int h = hit[static_cast<size_t>(y) * width + x];
      if (h < 0) continue;
      // Outline: a neighbour two pixels away sees another primitive (or none).
      bool edge = false;
      for (const auto& [dx, dy] : {std::pair{2, 0}, std::pair{-2, 0}, std::pair{0, 2}, std::pair{0, -2}}) {
        const int nx = x + dx, ny = y + dy;
        if (nx < 0 || ny < 0 || nx >= width || ny >= height) continue;
        edge |= hit[static_cast<size_t>(ny) * width + nx] != h;
      }
      const glm::dvec3 tint = Tint(h);
      for (int c = 0; c < 3; ++c) {
        float& value = out.at(x, y, c);
        value = edge ? static_cast<float>(tint[c]) : static_cast<float>(0.6 * value + 0.4 * tint[c] * 0.5);
      }
    }
  }
  return out;
}

}  // namespace vdtm
