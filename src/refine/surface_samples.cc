#include "refine/surface_samples.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "render/compositor.h"
#include "render/rasterizer.h"
#include "render/renderer.h"

namespace vdtm {
namespace {

// SplitMix64 (Steele, Lea, Flood 2014): a deterministic hash for the held-out split.
uint64_t Mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Does the source see the local point p of `face`? The renderer's visibility test against its
// depth map (render/compositor.h, VisibleIn), and the prepared photo's feather weight at the
// point at least `min_feather` (masks, pure blue, frame border, proxy silhouettes).
bool SeenBy(const Candidate& candidate, const LocalMesh& mesh, const glm::vec3& p, int32_t face,
            float min_feather) {
  const SourceView& view = *candidate.view;
  const glm::vec3 pc = view.camera.CamFromLocal(p);
  if (!(pc.z > 0.0f)) return false;
  const PinholeIntrinsics& k = view.camera.intrinsics;
  const double u = k.fx * pc.x / pc.z + k.cx, v = k.fy * pc.y / pc.z + k.cy;
  if (!(u >= 0.0 && v >= 0.0 && u < k.width && v < k.height)) return false;
  const int px = std::min(k.width - 1, static_cast<int>(u));
  const int py = std::min(k.height - 1, static_cast<int>(v));
  const TexelLevel& level0 = view.color[0];
  const size_t i = static_cast<size_t>(py) * k.width + px;
  const bool faint = level0.format == TexelFormat::kHalf
                         ? imath_half_to_float(level0.data_wide()[i].a) < min_feather
                         : level0.data()[i].a < min_feather * 255.0f;
  if (faint) return false;
  const glm::vec3 d = p - view.camera.center;
  const float cos_incidence =
      std::abs(glm::dot(mesh.face_normals[static_cast<size_t>(face)], d)) / glm::length(d);
  const float tan_incidence = std::sqrt(std::max(0.0f, 1.0f - cos_incidence * cos_incidence)) /
                              std::max(cos_incidence, 1e-6f);
  return VisibleIn(candidate, p, static_cast<float>(u), static_cast<float>(v), pc.z, face,
                   tan_incidence);
}

// The photo's own pixel of a world point (exact model), if it lies `border` inside the frame.
std::optional<glm::dvec2> PixelInside(const Camera& camera, const Image& image,
                                      const glm::dvec3& point_in_world, double border) {
  const auto xy = camera.ImageFromCam(image.cam_from_world * point_in_world);
  if (!xy || xy->x < border || xy->y < border || xy->x > camera.width - border ||
      xy->y > camera.height - border) {
    return std::nullopt;
  }
  return xy;
}

struct ScoredSample {
  double gradient;
  SurfaceSample sample;
};

// Every photo prepared as a source of the renderer, in model order.
void AddPreparedPhotos(const Reconstruction& model, const std::vector<const Image8*>& photos,
                       const std::vector<const std::vector<uint8_t>*>& validity,
                       Renderer* renderer) {
  const size_t n = model.images.size();
  std::vector<SourceView> prepared(n);
  static const std::vector<uint8_t> kAllValid;
  // PrepareSource throws nothing (it only checks invariants), so nothing leaves the region.
  tbb::parallel_for(size_t{0}, n, [&](size_t i) {
    const Image& image = model.images[i];
    VDTM_CHECK(photos[i] != nullptr);
    prepared[i] = renderer->PrepareSource(image.name, model.CameraOf(image), image.cam_from_world,
                                          *photos[i], validity[i] ? *validity[i] : kAllValid);
  });
  for (SourceView& view : prepared) renderer->AddPreparedSource(std::move(view), std::nullopt);
}

// Photo i's samples: up to `quota` proxy points it sees, with the other photos that see them.
std::vector<SurfaceSample> PhotoSamples(size_t i, const Reconstruction& model,
                                        const Renderer& renderer,
                                        const std::vector<Candidate>& candidates_of,
                                        const GreyPyramid* pyramid,
                                        const SurfaceSampleOptions& options, int quota) {
  const size_t n = model.images.size();
  const LocalMesh& local_mesh = renderer.mesh();
  const LocalFrame& frame = renderer.frame();
  const SourceView& view = renderer.sources()[i];
  const Image& image = model.images[i];
  const Camera& camera = model.CameraOf(image);
  // About eight grid points per kept sample (about half land on the proxy): the proxy seen
  // by this photo rasterised at that reduced resolution gives the candidates directly.
  const PinholeIntrinsics& k = view.camera.intrinsics;
  const double scale =
      std::min(1.0, std::sqrt(8.0 * quota / (static_cast<double>(k.width) * k.height)));
  const PinholeIntrinsics grid_k = k.Resized(std::max(1, static_cast<int>(k.width * scale)),
                                             std::max(1, static_cast<int>(k.height * scale)));
  const GBuffer g = Rasterize(local_mesh, ViewCamera::Make(grid_k, image.cam_from_world, frame),
                              GBufferContents::kFull);
  std::vector<ScoredSample> candidates;
  for (size_t t = 0; t < g.face_id.size(); ++t) {
    if (!g.Covered(t)) continue;
    const int32_t face = g.face_id[t];
    const glm::vec3 p = g.position[t];
    if (!SeenBy(candidates_of[i], local_mesh, p, face, options.min_feather)) continue;
    const glm::dvec3 world = frame.origin + glm::dvec3(p);
    const auto own = PixelInside(camera, image, world, options.border_pixels);
    if (!own) continue;
    ScoredSample c;
    c.gradient = pyramid->GradientMagnitude(0, own->x, own->y);
    if (!(c.gradient > 1e-4)) continue;
    c.sample.point_in_world = world;
    c.sample.photos.push_back(static_cast<uint32_t>(i));
    for (size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      if (!SeenBy(candidates_of[j], local_mesh, p, face, options.min_feather)) continue;
      const Image& other = model.images[j];
      if (!PixelInside(model.CameraOf(other), other, world, options.border_pixels)) continue;
      c.sample.photos.push_back(static_cast<uint32_t>(j));
    }
    if (c.sample.photos.size() >= 2) candidates.push_back(std::move(c));
  }
  // The most textured ones: the photometric residual's Jacobian scales with the gradient.
  const size_t keep = std::min(candidates.size(), static_cast<size_t>(quota));
  std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(keep),
                    candidates.end(), [](const ScoredSample& a, const ScoredSample& b) {
                      return a.gradient > b.gradient;
                    });
  std::vector<SurfaceSample> kept;
  for (size_t m = 0; m < keep; ++m) kept.push_back(std::move(candidates[m].sample));
  return kept;
}

}  // namespace

std::vector<SurfaceSample> SelectSurfaceSamples(const Reconstruction& model,
                                                const TriangleMesh& mesh,
                                                const std::vector<const Image8*>& photos,
                                                const std::vector<const std::vector<uint8_t>*>& validity,
                                                const std::vector<const GreyPyramid*>& pyramids,
                                                const SurfaceSampleOptions& options) {
  const size_t n = model.images.size();
  VDTM_CHECK(photos.size() == n && validity.size() == n && pyramids.size() == n);
  if (n < 2 || mesh.faces.empty() || options.max_samples <= 0) return {};

  const RenderOptions render_options;
  Renderer renderer(mesh, render_options);
  AddPreparedPhotos(model, photos, validity, &renderer);
  const auto& views = renderer.sources();
  std::vector<Candidate> candidates_of;
  for (size_t i = 0; i < n; ++i) {
    candidates_of.push_back(MakeCandidate(views[i], static_cast<int32_t>(i), render_options));
  }
  const int quota = std::max(1, options.max_samples / static_cast<int>(n));

  std::vector<std::vector<SurfaceSample>> per_photo(n);
  tbb::parallel_for(size_t{0}, n, [&](size_t i) {
    per_photo[i] = PhotoSamples(i, model, renderer, candidates_of, pyramids[i], options, quota);
  });

  std::vector<SurfaceSample> samples;
  for (auto& list : per_photo) {
    for (SurfaceSample& s : list) samples.push_back(std::move(s));
  }
  const uint64_t threshold =
      static_cast<uint64_t>(std::clamp(options.heldout_fraction, 0.0, 1.0) *
                            static_cast<double>(std::numeric_limits<uint64_t>::max()));
  for (size_t k = 0; k < samples.size(); ++k) {
    samples[k].heldout =
        options.heldout_fraction > 0.0 && Mix(options.seed * 0x100000001B3ull + k) < threshold;
  }
  return samples;
}

}  // namespace vdtm
