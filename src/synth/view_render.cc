#include "synth/view_render.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "synth/random.h"

namespace vdtm {

glm::dvec3 SynthRayGrid::At(double x, double y) const {
  const double cx = std::clamp(x, 0.0, static_cast<double>(width));
  const double cy = std::clamp(y, 0.0, static_cast<double>(height));
  const int ix = std::min(static_cast<int>(cx), width - 1);
  const int iy = std::min(static_cast<int>(cy), height - 1);
  const double fx = cx - ix, fy = cy - iy;
  const size_t stride = static_cast<size_t>(width) + 1;
  const size_t i00 = static_cast<size_t>(iy) * stride + ix;
  const glm::dvec3 top = glm::mix(corner_rays[i00], corner_rays[i00 + 1], fx);
  const glm::dvec3 bottom = glm::mix(corner_rays[i00 + stride], corner_rays[i00 + stride + 1], fx);
  return glm::mix(top, bottom, fy);
}

SynthRayGrid MakePinholeRayGrid(int width, int height, double fx, double fy, double cx, double cy) {
  SynthRayGrid grid;
  grid.width = width;
  grid.height = height;
  grid.corner_rays.reserve(static_cast<size_t>(width + 1) * (height + 1));
  for (int y = 0; y <= height; ++y) {
    for (int x = 0; x <= width; ++x) {
      grid.corner_rays.emplace_back((x - cx) / fx, (y - cy) / fy, 1.0);
    }
  }
  return grid;
}

SynthViewImages RenderSynthView(const SynthShader& shader, const SynthRayGrid& rays,
                                const Rigid3d& cam_from_world, int samples_per_axis,
                                uint64_t seed) {
  VDTM_CHECK(samples_per_axis >= 1 && rays.width > 0 && rays.height > 0);
  VDTM_CHECK(rays.corner_rays.size() == static_cast<size_t>(rays.width + 1) * (rays.height + 1));
  const int w = rays.width, h = rays.height, n = samples_per_axis;
  SynthViewImages out{FloatImage(w, h, 3), FloatImage(w, h, 1)};
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const glm::mat3 rotation(world_from_cam.RotationMatrix());
  const glm::vec3 center(world_from_cam.translation);
  const float inv_count = 1.0f / static_cast<float>(n * n);

  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& range) {
    for (int y = range.begin(); y < range.end(); ++y) {
      for (int x = 0; x < w; ++x) {
        glm::vec3 sum(0.0f);
        int occluded = 0;
        const uint64_t pixel_seed = SynthHash(seed, static_cast<uint64_t>(y) * w + x);
        for (int j = 0; j < n; ++j) {
          for (int i = 0; i < n; ++i) {
            const uint64_t hash = SynthHash(pixel_seed, static_cast<uint64_t>(j * n + i));
            const double jx = SynthUnit(hash), jy = SynthUnit(SynthMix64(hash));
            const glm::dvec3 d = rays.At(x + (i + jx) / n, y + (j + jy) / n);
            const SynthRay ray{center, glm::normalize(rotation * glm::vec3(d))};
            std::optional<SynthSurface> first;
            sum += shader.Radiance(ray, &first);
            if (first && IsOccluderMaterial(first->material)) ++occluded;
          }
        }
        float* px = out.radiance.pixel(x, y);
        px[0] = sum.x * inv_count;
        px[1] = sum.y * inv_count;
        px[2] = sum.z * inv_count;
        out.occluder.at(x, y) = static_cast<float>(occluded) * inv_count;
      }
    }
  });
  return out;
}

}  // namespace vdtm
