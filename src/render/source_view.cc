#include "render/source_view.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"

namespace vdtm {
namespace {

// Relative depth step between neighbouring depth-map pixels of different faces that counts as
// a discontinuity (an occlusion edge) rather than a crease.
constexpr float kDepthJump = 0.02f;
// Where the pinhole pixel has no preimage: far enough outside that bilinear taps see only the
// constant border.
constexpr float kOutside = -16.0f;

template <typename F>
void ParallelRows(int height, const F& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, height), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y != r.end(); ++y) body(y);
  });
}

}  // namespace

bool SourceViewOptions::Validate(std::string* why) const {
  if (!(feather_fraction >= 0.0 && feather_fraction <= 0.5)) {
    *why = "feather fraction must lie in [0, 0.5] (a fraction of the image diagonal)";
    return false;
  }
  if (!(depth_map_scale > 0.0 && depth_map_scale <= 1.0)) {
    *why = "depth-map scale must lie in (0, 1]";
    return false;
  }
  return true;
}

UndistortionMap UndistortionMap::Make(const Camera& camera) {
  UndistortionMap map;
  map.pinhole = IdealPinholeOf(camera);
  const PinholeIntrinsics& k = map.pinhole;
  const size_t pixels = static_cast<size_t>(k.width) * k.height;
  map.map_x.assign(pixels, kOutside);
  map.map_y.assign(pixels, kOutside);
  ParallelRows(k.height, [&](int y) {
    for (int x = 0; x < k.width; ++x) {
      const glm::dvec3 ray(((x + 0.5) - k.cx) / k.fx, ((y + 0.5) - k.cy) / k.fy, 1.0);
      const std::optional<glm::dvec2> pixel = camera.ImageFromCam(ray);
      if (!pixel || !std::isfinite(pixel->x) || !std::isfinite(pixel->y)) continue;
      // Past a fold of a strong distortion (OPENCV k1 = -0.5 beyond r = 0.816) the projection
      // lands on a photo pixel that shows another ray (a ghost): keep the pixel only if the
      // model's inverse, which stays on the branch through the principal point, gives it back.
      const std::optional<glm::dvec3> back = camera.CamFromImage(*pixel);
      if (!back || std::hypot(back->x - ray.x, back->y - ray.y) >
                       1e-6 * (1.0 + std::hypot(ray.x, ray.y))) {
        continue;
      }
      const size_t i = static_cast<size_t>(y) * k.width + x;
      // cv::remap puts pixel centres at integer coordinates; COLMAP at +0.5.
      map.map_x[i] = static_cast<float>(pixel->x - 0.5);
      map.map_y[i] = static_cast<float>(pixel->y - 0.5);
    }
  });
  return map;
}

SourceView PrepareSourceView(const std::string& name, const Camera& camera,
                             const Rigid3d& cam_from_world, const FloatImage& photo_linear,
                             const FloatImage* validity, const UndistortionMap* undistortion,
                             const LocalMesh& mesh, const LocalFrame& frame,
                             const SourceViewOptions& options) {
  VDTM_CHECK(photo_linear.channels >= 3);
  VDTM_CHECK(photo_linear.width == static_cast<int>(camera.width) &&
             photo_linear.height == static_cast<int>(camera.height));
  VDTM_CHECK(validity == nullptr || (validity->width == photo_linear.width &&
                                     validity->height == photo_linear.height &&
                                     validity->channels == 1));
  const bool distorted = !IsPinholeModel(camera);
  VDTM_CHECK_MSG(!distorted || undistortion != nullptr, "a distorted camera needs its map");

  SourceView view;
  view.name = name;
  const PinholeIntrinsics k = IdealPinholeOf(camera);
  view.camera = ViewCamera::Make(k, cam_from_world, frame);
  const int w = k.width, h = k.height;
  const size_t pixels = static_cast<size_t>(w) * h;
  view.texels.assign(pixels, glm::vec4(0.0f));

  // 1. Colour and validity on the ideal pinhole grid.
  cv::Mat valid(h + 2, w + 2, CV_8U, cv::Scalar(0));  // one pixel of 0 border: the frame edge
  if (!distorted) {
    ParallelRows(h, [&](int y) {
      uint8_t* valid_row = valid.ptr<uint8_t>(y + 1) + 1;
      for (int x = 0; x < w; ++x) {
        const float* rgb = photo_linear.pixel(x, y);
        const size_t i = static_cast<size_t>(y) * w + x;
        view.texels[i] = glm::vec4(rgb[0], rgb[1], rgb[2], 0.0f);
        valid_row[x] = (validity == nullptr || validity->at(x, y) >= 0.5f) ? 1 : 0;
      }
    });
  } else {
    VDTM_CHECK(undistortion->pinhole.width == w && undistortion->pinhole.height == h);
    // One 4-channel remap, colour + binary validity, straight into the texels: a pinhole pixel
    // is valid only if every tap it blends is inside the photo and unmasked.
    cv::Mat src(photo_linear.height, photo_linear.width, CV_32FC4);
    ParallelRows(photo_linear.height, [&](int y) {
      float* out = src.ptr<float>(y);
      for (int x = 0; x < photo_linear.width; ++x) {
        const float* rgb = photo_linear.pixel(x, y);
        out[4 * x] = rgb[0];
        out[4 * x + 1] = rgb[1];
        out[4 * x + 2] = rgb[2];
        out[4 * x + 3] = (validity == nullptr || validity->at(x, y) >= 0.5f) ? 1.0f : 0.0f;
      }
    });
    const cv::Mat map_x(h, w, CV_32F, const_cast<float*>(undistortion->map_x.data()));
    const cv::Mat map_y(h, w, CV_32F, const_cast<float*>(undistortion->map_y.data()));
    cv::Mat dst(h, w, CV_32FC4, view.texels.data());
    cv::remap(src, dst, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    VDTM_CHECK(dst.data == reinterpret_cast<uchar*>(view.texels.data()));
    ParallelRows(h, [&](int y) {
      uint8_t* valid_row = valid.ptr<uint8_t>(y + 1) + 1;
      glm::vec4* texel = &view.texels[static_cast<size_t>(y) * w];
      for (int x = 0; x < w; ++x) {
        valid_row[x] = texel[x].w >= 0.999f ? 1 : 0;
        texel[x].w = 0.0f;
      }
    });
  }

  // Usable pixels (inside the frame, unmasked), before silhouettes join the feather's zeros.
  std::vector<uint8_t> usable(pixels);
  ParallelRows(h, [&](int y) {
    const uint8_t* valid_row = valid.ptr<uint8_t>(y + 1) + 1;
    std::copy(valid_row, valid_row + w, usable.begin() + static_cast<size_t>(y) * w);
  });

  // 2. Depth map ("shadow map", thesis §6.3.1) with face ids.
  const int dw = std::max(1, static_cast<int>(std::lround(w * options.depth_map_scale)));
  const int dh = std::max(1, static_cast<int>(std::lround(h * options.depth_map_scale)));
  view.depth_camera = ViewCamera::Make(k.Resized(dw, dh), cam_from_world, frame);
  GBuffer depth = Rasterize(mesh, view.depth_camera, GBufferContents::kDepthAndFace);

  // 3. Silhouettes and depth jumps of the proxy in this photo become zeros of the feather.
  if (options.feather_silhouettes) {
    // Each face's plane n . P = d in the depth camera's frame. A neighbour of another face lies
    // on a jump only if it is also off the continuation of this pixel's plane: at grazing
    // incidence the depth of one plane changes by far more than kDepthJump from pixel to pixel,
    // and the seams between its faces are no occlusion edges.
    const ViewCamera& dc = view.depth_camera;
    const PinholeIntrinsics& dk = dc.intrinsics;
    std::vector<glm::dvec4> planes(mesh.faces.size());
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      const glm::dvec3 n = glm::dmat3(dc.rotation) * glm::dvec3(mesh.face_normals[f]);
      const glm::dvec3 p0 = glm::dvec3(dc.CamFromLocal(mesh.vertices[mesh.faces[f][0]]));
      planes[f] = glm::dvec4(n, glm::dot(n, p0));
    }
    const auto on_plane_of = [&](int32_t face, int x, int y, float z) {
      const glm::dvec4& plane = planes[static_cast<size_t>(face)];
      const glm::dvec3 ray(((x + 0.5) - dk.cx) / dk.fx, ((y + 0.5) - dk.cy) / dk.fy, 1.0);
      const double z_plane = plane.w / glm::dot(glm::dvec3(plane), ray);
      return std::abs(z_plane - z) <= kDepthJump * z;
    };
    std::vector<uint8_t> edge(static_cast<size_t>(dw) * dh, 0);
    ParallelRows(dh, [&](int y) {
      for (int x = 0; x < dw; ++x) {
        const size_t i = static_cast<size_t>(y) * dw + x;
        if (depth.face_id[i] == kNoFace) continue;
        const float z = depth.depth[i];
        const int nx[4] = {x - 1, x + 1, x, x};
        const int ny[4] = {y, y, y - 1, y + 1};
        for (int j = 0; j < 4 && !edge[i]; ++j) {
          if (nx[j] < 0 || ny[j] < 0 || nx[j] >= dw || ny[j] >= dh) continue;
          const size_t n = static_cast<size_t>(ny[j]) * dw + nx[j];
          if (depth.face_id[n] == kNoFace) {
            edge[i] = 1;
          } else if (depth.face_id[n] != depth.face_id[i] &&
                     std::abs(depth.depth[n] - z) > kDepthJump * std::min(z, depth.depth[n]) &&
                     !on_plane_of(depth.face_id[i], nx[j], ny[j], depth.depth[n])) {
            edge[i] = 1;  // both sides of a jump see it, each from its own pixel
          }
        }
      }
    });
    const double sx = static_cast<double>(dw) / w, sy = static_cast<double>(dh) / h;
    ParallelRows(h, [&](int y) {
      uint8_t* valid_row = valid.ptr<uint8_t>(y + 1) + 1;
      const int dy = std::min(dh - 1, static_cast<int>((y + 0.5) * sy));
      for (int x = 0; x < w; ++x) {
        const int dx = std::min(dw - 1, static_cast<int>((x + 0.5) * sx));
        if (edge[static_cast<size_t>(dy) * dw + dx]) valid_row[x] = 0;
      }
    });
  }

  // 4. Feather: distance (pixels) to the nearest invalid pixel, frame edge or silhouette, ramped
  // over feather_fraction of the diagonal by t (2 - t): continuous, and flat where it reaches 1.
  // Silhouette pixels lie on the proxy and are usable by their own camera, so the edge counts
  // as half a pixel away (the distance is taken + 0.5): a photo still reproduces itself to its
  // outline (epipole consistency) while its weight near the outline is small.
  cv::Mat distance;
  cv::distanceTransform(valid, distance, cv::DIST_L2, cv::DIST_MASK_5, CV_32F);
  const double ramp = std::max(1.0, options.feather_fraction * std::hypot(w, h));
  const float inv_ramp = static_cast<float>(1.0 / ramp);
  ParallelRows(h, [&](int y) {
    const float* d = distance.ptr<float>(y + 1) + 1;
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const float t = usable[i] ? std::min(1.0f, (d[x] + 0.5f) * inv_ramp) : 0.0f;
      // Colour premultiplied by the feather: bilinear taps on masked or outside texels then
      // add nothing, so neither an occluder's colour nor pure blue leaks into a sample.
      const float feather = t * (2.0f - t);
      glm::vec4& texel = view.texels[i];
      texel = glm::vec4(glm::vec3(texel) * feather, feather);
    }
  });

  view.depth = std::move(depth.depth);
  view.depth_face = std::move(depth.face_id);

  // 5. Mip pyramid of the premultiplied texels (premultiplied averages stay correct colours).
  if (options.mipmaps) {
    const glm::vec4* prev = view.texels.data();
    int pw = w, ph = h;
    while (pw > 1 || ph > 1) {
      SourceView::Level level;
      level.width = (pw + 1) / 2;
      level.height = (ph + 1) / 2;
      level.texels.resize(static_cast<size_t>(level.width) * level.height);
      ParallelRows(level.height, [&](int y) {
        const int y0 = std::min(2 * y, ph - 1), y1 = std::min(2 * y + 1, ph - 1);
        for (int x = 0; x < level.width; ++x) {
          const int x0 = std::min(2 * x, pw - 1), x1 = std::min(2 * x + 1, pw - 1);
          level.texels[static_cast<size_t>(y) * level.width + x] =
              0.25f * (prev[static_cast<size_t>(y0) * pw + x0] + prev[static_cast<size_t>(y0) * pw + x1] +
                       prev[static_cast<size_t>(y1) * pw + x0] + prev[static_cast<size_t>(y1) * pw + x1]);
        }
      });
      view.pyramid.push_back(std::move(level));
      prev = view.pyramid.back().texels.data();
      pw = view.pyramid.back().width;
      ph = view.pyramid.back().height;
    }
  }
  return view;
}

}  // namespace vdtm
