#include "render/source_view.h"

#include <algorithm>
#include <cmath>

#include <sys/mman.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/image_cv.h"
#include "core/parallel_rows.h"

namespace vdtm {
namespace {

// Relative depth step between neighbouring depth-map pixels of different faces that counts as
// a discontinuity (an occlusion edge) rather than a crease.
constexpr float kDepthJump = 0.02f;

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

FileMapping::~FileMapping() {
  if (base != nullptr) ::munmap(base, length);
}

size_t SourceView::BytesFrom(int level) const {
  size_t bytes = 0;
  for (int l = level; l < color_levels(); ++l) {
    bytes += color[l].byte_count();
  }
  const size_t id_bytes = short_face_ids ? sizeof(uint16_t) : sizeof(int32_t);
  for (int l = DepthLevelFor(level); l < depth_levels(); ++l) {
    bytes += id_bytes * static_cast<size_t>(depth[l].width) * depth[l].height;
  }
  return bytes;
}

namespace {

// Linear 16-bit value of each 8-bit sRGB code, for resampling distorted photos in linear light.
const uint16_t* LinearU16Table() {
  static const std::vector<uint16_t> table = [] {
    std::vector<uint16_t> t(256);
    const float* lut = SrgbDecodeTable();
    for (int c = 0; c < 256; ++c) t[c] = static_cast<uint16_t>(std::lround(lut[c] * 65535.0f));
    return t;
  }();
  return table.data();
}

// The next coarser depth level: the texel nearest each coarse texel's centre (point sampling
// keeps depth and face of one real surface; a mean would invent depths across silhouettes).
DepthLevel DownsampleDepth(const DepthLevel& fine) {
  DepthLevel level;
  level.width = (fine.width + 1) / 2;
  level.height = (fine.height + 1) / 2;
  const size_t n = static_cast<size_t>(level.width) * level.height;
  const auto sample = [&](const auto& from, auto* to) {
    to->resize(n);
    for (int y = 0; y < level.height; ++y) {
      const int fy = std::min(2 * y + 1, fine.height - 1);
      for (int x = 0; x < level.width; ++x) {
        const int fx = std::min(2 * x + 1, fine.width - 1);
        (*to)[static_cast<size_t>(y) * level.width + x] = from[static_cast<size_t>(fy) * fine.width + fx];
      }
    }
  };
  if (!fine.face16.empty()) {
    sample(fine.face16, &level.face16);
  } else {
    sample(fine.face32, &level.face32);
  }
  return level;
}

// The usable pixels of level 0 (alpha not 0): `valid` for the distance transform, with one
// pixel of 0 border (the frame edge), and `usable` per pixel.
struct ValidPixels {
  cv::Mat valid;
  std::vector<uint8_t> usable;
};

ValidPixels ValidPixelsOf(const TexelLevel& level0, int w, int h) {
  ValidPixels out;
  out.valid = cv::Mat(h + 2, w + 2, CV_8U, cv::Scalar(0));  // one pixel of 0 border: the frame edge
  out.usable.resize(static_cast<size_t>(w) * h);
  cv::Mat& valid = out.valid;
  std::vector<uint8_t>& usable = out.usable;
  ParallelRows(h, [&](int y) {
    uint8_t* valid_row = valid.ptr<uint8_t>(y + 1) + 1;
    const size_t row = static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const bool alpha = level0.format == TexelFormat::kHalf ? level0.wide[row + x].a != 0
                                                             : level0.texels[row + x].a != 0;
      valid_row[x] = alpha ? 1 : 0;
      usable[static_cast<size_t>(y) * w + x] = valid_row[x];
    }
  });
  return out;
}

// The depth map's pixels on a silhouette or a depth jump of the proxy (1), of dw x dh.
std::vector<uint8_t> DepthEdges(const GBuffer& depth, const LocalMesh& mesh,
                                const ViewCamera& depth_camera, int dw, int dh) {
  // Each face's plane n . P = d in the depth camera's frame. A neighbour of another face lies
  // on a jump only if it is also off the continuation of this pixel's plane: at grazing
  // incidence the depth of one plane changes by far more than kDepthJump from pixel to pixel,
  // and the seams between its faces are no occlusion edges.
  const ViewCamera& dc = depth_camera;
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
  return edge;
}

// The depth map's edges (dw x dh) become zeros of `valid` (w x h, bordered).
void ClearEdges(const std::vector<uint8_t>& edge, int dw, int dh, int w, int h, cv::Mat* valid) {
  const double sx = static_cast<double>(dw) / w, sy = static_cast<double>(dh) / h;
  ParallelRows(h, [&](int y) {
    uint8_t* valid_row = valid->ptr<uint8_t>(y + 1) + 1;
    const int dy = std::min(dh - 1, static_cast<int>((y + 0.5) * sy));
    for (int x = 0; x < w; ++x) {
      const int dx = std::min(dw - 1, static_cast<int>((x + 0.5) * sx));
      if (edge[static_cast<size_t>(dy) * dw + dx]) valid_row[x] = 0;
    }
  });
}

// The feather from the distance to the nearest pixel that is not `valid`, into level 0's alpha
// (0 where a pixel is not `usable`); releases `valid`.
void StoreFeather(const std::vector<uint8_t>& usable, double feather_fraction, int w, int h,
                  cv::Mat* valid, TexelLevel* level0) {
  cv::Mat distance;
  cv::distanceTransform(*valid, distance, cv::DIST_L2, cv::DIST_MASK_5, CV_32F);
  valid->release();
  const double ramp = std::max(1.0, feather_fraction * std::hypot(w, h));
  const float inv_ramp = static_cast<float>(1.0 / ramp);
  ParallelRows(h, [&](int y) {
    const float* d = distance.ptr<float>(y + 1) + 1;
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      const float t = usable[i] ? std::min(1.0f, (d[x] + 0.5f) * inv_ramp) : 0.0f;
      const float feather = t * (2.0f - t);
      if (level0->format == TexelFormat::kHalf) {
        level0->wide[i].a = imath_float_to_half(feather);
      } else {
        level0->texels[i].a = static_cast<uint8_t>(std::lround(feather * 255.0f));
      }
    }
  });
  distance.release();
}

// The depth map's face ids as the view's depth level 0 (16 bits where the mesh allows), and the
// coarser levels; empties *depth.
void StoreDepthLevels(const LocalMesh& mesh, int dw, int dh, GBuffer* depth, SourceView* view) {
  view->depth.clear();
  view->face_planes = mesh.face_planes;
  view->short_face_ids = UsesShortFaceIds(mesh.faces.size());
  DepthLevel base;
  base.width = dw;
  base.height = dh;
  if (view->short_face_ids) {
    base.face16.resize(depth->face_id.size());
    for (size_t i = 0; i < depth->face_id.size(); ++i) {
      base.face16[i] = depth->face_id[i] == kNoFace ? kNoFace16 : static_cast<uint16_t>(depth->face_id[i]);
    }
  } else {
    base.face32 = std::move(depth->face_id);
  }
  *depth = GBuffer();
  view->depth.push_back(std::move(base));
  while (std::max(view->depth.back().width, view->depth.back().height) > kPreselectDepthSize) {
    view->depth.push_back(DownsampleDepth(view->depth.back()));
  }
}

// Steps 2-5 of the preparation, once level 0 holds the pinhole colour with alpha 255 where the
// photo is usable (inside the frame, unmasked) and 0 elsewhere.
void FinishSourceView(const Rigid3d& cam_from_world, const LocalMesh& mesh,
                      const LocalFrame& frame, const SourceViewOptions& options,
                      SourceView* view_out) {
  SourceView& view = *view_out;
  const PinholeIntrinsics& k = view.camera.intrinsics;
  const int w = k.width, h = k.height;
  TexelLevel& level0 = view.color[0];
  ValidPixels pixels = ValidPixelsOf(level0, w, h);

  // 2. Depth map ("shadow map", thesis §6.3.1) with face ids.
  const int dw = std::max(1, static_cast<int>(std::lround(w * options.depth_map_scale)));
  const int dh = std::max(1, static_cast<int>(std::lround(h * options.depth_map_scale)));
  const ViewCamera depth_camera = ViewCamera::Make(k.Resized(dw, dh), cam_from_world, frame);
  GBuffer depth = Rasterize(mesh, depth_camera, GBufferContents::kDepthAndFace);

  // 3. Silhouettes and depth jumps of the proxy in this photo become zeros of the feather.
  if (options.feather_silhouettes) {
    ClearEdges(DepthEdges(depth, mesh, depth_camera, dw, dh), dw, dh, w, h, &pixels.valid);
  }

  // 4. Feather: distance (pixels) to the nearest invalid pixel, frame edge or silhouette, ramped
  // over feather_fraction of the diagonal by t (2 - t): continuous, and flat where it reaches 1.
  // Silhouette pixels lie on the proxy and are usable by their own camera, so the edge counts
  // as half a pixel away (the distance is taken + 0.5): a photo still reproduces itself to its
  // outline (epipole consistency) while its weight near the outline is small. The feather is
  // stored in alpha, 8 bits; samples premultiply by it (SampleLevel), so neither an occluder's
  // colour nor pure blue leaks into a sample.
  StoreFeather(pixels.usable, options.feather_fraction, w, h, &pixels.valid, &level0);

  // Depth levels, down to the size preselection reads.
  StoreDepthLevels(mesh, dw, dh, &depth, &view);

  // 5. Mip pyramid of the colour (premultiplied averages stay correct colours).
  if (options.mipmaps) {
    while (view.color.back().width > 1 || view.color.back().height > 1) {
      view.color.push_back(Downsample(view.color.back()));
    }
  }
  view.first_resident = 0;
}

SourceView StartSourceView(const std::string& name, const Camera& camera,
                           const Rigid3d& cam_from_world, const LocalFrame& frame,
                           TexelFormat format) {
  SourceView view;
  view.name = name;
  const PinholeIntrinsics k = IdealPinholeOf(camera);
  view.camera = ViewCamera::Make(k, cam_from_world, frame);
  view.color.resize(1);
  view.color[0].width = k.width;
  view.color[0].height = k.height;
  view.color[0].format = format;
  if (format == TexelFormat::kHalf) {
    view.color[0].wide.resize(static_cast<size_t>(k.width) * k.height);
  } else {
    view.color[0].texels.resize(static_cast<size_t>(k.width) * k.height);
  }
  return view;
}

}  // namespace

namespace {

// A linear value as a half float, clamped to what one holds ([0, 65504]; NaN to 0).
inline uint16_t ToHalf(float v) {
  return imath_float_to_half(v > 0.0f ? std::min(v, 65504.0f) : 0.0f);
}

// Level 0 of `view` (its format chosen, the pinhole's size) from a photo of pw x ph given by
// `linear_at(x, y)` (linear RGB) and `usable_at(x, y)`; through `undistortion` when it is not
// null. Resampling goes through linear 16-bit integers (cv::remap), the colour divided by
// `scale` (>= the photo's largest value for half floats, so values above 1 survive).
template <class LinearAt, class UsableAt>
void FillLevel0(const LinearAt& linear_at, const UsableAt& usable_at, int pw, int ph,
                const UndistortionMap* undistortion, float scale, SourceView* view) {
  TexelLevel& level0 = view->color[0];
  const bool wide = level0.format == TexelFormat::kHalf;
  if (undistortion == nullptr) {
    const uint8_t* encode = SrgbEncodeTable();
    ParallelRows(ph, [&](int y) {
      const size_t row = static_cast<size_t>(y) * pw;
      for (int x = 0; x < pw; ++x) {
        const glm::vec3 rgb = linear_at(x, y);
        const bool usable = usable_at(x, y);
        if (wide) {
          level0.wide[row + x] = {ToHalf(rgb.r), ToHalf(rgb.g), ToHalf(rgb.b), ToHalf(usable ? 1.0f : 0.0f)};
        } else {
          level0.texels[row + x] = {EncodeSrgb8(rgb.r, encode), EncodeSrgb8(rgb.g, encode),
                                    EncodeSrgb8(rgb.b, encode), static_cast<uint8_t>(usable ? 255 : 0)};
        }
      }
    });
    return;
  }
  VDTM_CHECK(undistortion->pinhole.width == view->width() && undistortion->pinhole.height == view->height());
  const float inv_scale = 1.0f / scale;
  cv::Mat src(ph, pw, CV_16UC4);
  ParallelRows(ph, [&](int y) {
    uint16_t* out = src.ptr<uint16_t>(y);
    for (int x = 0; x < pw; ++x) {
      const glm::vec3 rgb = linear_at(x, y);
      for (int c = 0; c < 3; ++c) {
        out[4 * x + c] = static_cast<uint16_t>(std::clamp(rgb[c] * inv_scale, 0.0f, 1.0f) * 65535.0f + 0.5f);
      }
      out[4 * x + 3] = usable_at(x, y) ? 65535 : 0;
    }
  });
  RemapToPinhole(src, *undistortion, scale, &level0);
}

void CheckInputs(const Camera& camera, int width, int height, const UndistortionMap* undistortion) {
  VDTM_CHECK(width == static_cast<int>(camera.width) && height == static_cast<int>(camera.height));
  VDTM_CHECK_MSG(IsPinholeModel(camera) || undistortion != nullptr, "a distorted camera needs its map");
}

// A decoded photo of 3 interleaved channels and its validity (empty: all valid) fit the camera.
template <class Photo>
void CheckPhoto(const Camera& camera, const Photo& photo, const std::vector<uint8_t>& validity,
                const UndistortionMap* undistortion) {
  CheckInputs(camera, photo.width, photo.height, undistortion);
  const size_t pixels = static_cast<size_t>(photo.width) * photo.height;
  VDTM_CHECK(photo.channels == 3 && photo.data.size() == 3 * pixels);
  VDTM_CHECK(validity.empty() || validity.size() == pixels);
}

}  // namespace

SourceView PrepareSourceView(const std::string& name, const Camera& camera,
                             const Rigid3d& cam_from_world, const FloatImage& photo_linear,
                             const FloatImage* validity, const UndistortionMap* undistortion,
                             const LocalMesh& mesh, const LocalFrame& frame,
                             const SourceViewOptions& options) {
  VDTM_CHECK(photo_linear.channels >= 3);
  CheckInputs(camera, photo_linear.width, photo_linear.height, undistortion);
  VDTM_CHECK(validity == nullptr || (validity->width == photo_linear.width &&
                                     validity->height == photo_linear.height &&
                                     validity->channels == 1));
  const bool wide = options.precision == SourceViewOptions::Precision::k16;
  SourceView view = StartSourceView(name, camera, cam_from_world, frame,
                                    wide ? TexelFormat::kHalf : TexelFormat::kSrgb8);
  float scale = 1.0f;
  if (wide) {
    for (size_t i = 0; i < photo_linear.data.size(); ++i) {
      if (i % photo_linear.channels < 3 && photo_linear.data[i] <= 65504.0f) scale = std::max(scale, photo_linear.data[i]);
    }
  }
  FillLevel0(
      [&](int x, int y) {
        const float* rgb = photo_linear.pixel(x, y);
        return glm::vec3(rgb[0], rgb[1], rgb[2]);
      },
      [&](int x, int y) { return validity == nullptr || validity->at(x, y) >= 0.5f; },
      photo_linear.width, photo_linear.height, IsPinholeModel(camera) ? nullptr : undistortion,
      scale, &view);
  FinishSourceView(cam_from_world, mesh, frame, options, &view);
  return view;
}

SourceView PrepareSourceView(const std::string& name, const Camera& camera,
                             const Rigid3d& cam_from_world, const HalfImage& photo,
                             const std::vector<uint8_t>& validity,
                             const UndistortionMap* undistortion, const LocalMesh& mesh,
                             const LocalFrame& frame, const SourceViewOptions& options) {
  CheckPhoto(camera, photo, validity, undistortion);
  SourceView view = StartSourceView(name, camera, cam_from_world, frame, TexelFormat::kHalf);
  const auto usable_at = [&](size_t i) { return validity.empty() || validity[i] != 0; };
  if (IsPinholeModel(camera)) {
    // The photo's half floats are the texels', kept in [0, 65504]: negative values and NaN
    // become 0, infinity the largest half.
    const auto sane = [](uint16_t h) -> uint16_t {
      if (h & 0x8000u) return 0;
      if ((h & 0x7c00u) == 0x7c00u) return (h & 0x03ffu) != 0 ? 0 : 0x7bffu;
      return h;
    };
    const uint16_t one = imath_float_to_half(1.0f);
    RgbaHalf* texels = view.color[0].wide.data();
    ParallelRows(photo.height, [&](int y) {
      const size_t row = static_cast<size_t>(y) * photo.width;
      for (int x = 0; x < photo.width; ++x) {
        const uint16_t* rgb = &photo.data[3 * (row + x)];
        texels[row + x] = {sane(rgb[0]), sane(rgb[1]), sane(rgb[2]), usable_at(row + x) ? one : uint16_t{0}};
      }
    });
    FinishSourceView(cam_from_world, mesh, frame, options, &view);
    return view;
  }
  float scale = 1.0f;
  for (const uint16_t h : photo.data) {
    const float v = imath_half_to_float(h);
    if (v <= 65504.0f) scale = std::max(scale, v);
  }
  FillLevel0(
      [&](int x, int y) {
        const uint16_t* rgb = &photo.data[3 * (static_cast<size_t>(y) * photo.width + x)];
        return glm::vec3(imath_half_to_float(rgb[0]), imath_half_to_float(rgb[1]),
                         imath_half_to_float(rgb[2]));
      },
      [&](int x, int y) { return usable_at(static_cast<size_t>(y) * photo.width + x); },
      photo.width, photo.height, undistortion, scale, &view);
  FinishSourceView(cam_from_world, mesh, frame, options, &view);
  return view;
}

SourceView PrepareSourceView(const std::string& name, const Camera& camera,
                             const Rigid3d& cam_from_world, const Image8& photo,
                             const std::vector<uint8_t>& validity,
                             const UndistortionMap* undistortion, const LocalMesh& mesh,
                             const LocalFrame& frame, const SourceViewOptions& options) {
  CheckPhoto(camera, photo, validity, undistortion);
  const bool distorted = !IsPinholeModel(camera);

  SourceView view = StartSourceView(name, camera, cam_from_world, frame, TexelFormat::kSrgb8);
  const int w = view.width(), h = view.height();
  const auto usable_at = [&](size_t i) { return validity.empty() || validity[i] != 0; };
  if (!distorted) {
    ParallelRows(h, [&](int y) {
      const size_t row = static_cast<size_t>(y) * w;
      const uint8_t* in = &photo.data[3 * row];
      Rgba8* out = &view.color[0].texels[row];
      for (int x = 0; x < w; ++x) {
        out[x] = {in[3 * x], in[3 * x + 1], in[3 * x + 2],
                  static_cast<uint8_t>(usable_at(row + x) ? 255 : 0)};
      }
    });
  } else {
    VDTM_CHECK(undistortion->pinhole.width == w && undistortion->pinhole.height == h);
    const uint16_t* linear = LinearU16Table();
    cv::Mat src(photo.height, photo.width, CV_16UC4);
    ParallelRows(photo.height, [&](int y) {
      const size_t row = static_cast<size_t>(y) * photo.width;
      const uint8_t* in = &photo.data[3 * row];
      uint16_t* out = src.ptr<uint16_t>(y);
      for (int x = 0; x < photo.width; ++x) {
        out[4 * x] = linear[in[3 * x]];
        out[4 * x + 1] = linear[in[3 * x + 1]];
        out[4 * x + 2] = linear[in[3 * x + 2]];
        out[4 * x + 3] = usable_at(row + x) ? 65535 : 0;
      }
    });
    RemapToPinhole(src, *undistortion, 1.0f, &view.color[0]);
  }
  FinishSourceView(cam_from_world, mesh, frame, options, &view);
  return view;
}

}  // namespace vdtm
