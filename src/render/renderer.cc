#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "render/compositor.h"
#include "render/preselect.h"
#include "render/supersample.h"
#include "render/vertex_weights.h"

namespace vdtm {
namespace {

bool SameCamera(const Camera& a, const Camera& b) {
  return a.model == b.model && a.width == b.width && a.height == b.height && a.params == b.params;
}

// A view-independent order of the photos per face (the "baked atlas" baseline): by the
// projected area per unit surface at the face's centroid, cos(incidence) f^2 / z^2, photos that
// see the centroid first. Returns faces x candidates ranks (0 = best).
std::vector<int32_t> RankPhotosPerFace(const LocalMesh& mesh, const std::vector<Candidate>& cands) {
  const size_t n = cands.size();
  std::vector<int32_t> rank(mesh.faces.size() * n, 0);
  std::vector<std::pair<float, int32_t>> scored(n);
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const glm::vec3 normal = mesh.face_normals[f];
    const auto& face = mesh.faces[f];
    const glm::vec3 p =
        (mesh.vertices[face[0]] + mesh.vertices[face[1]] + mesh.vertices[face[2]]) / 3.0f;
    for (size_t j = 0; j < n; ++j) {
      const Candidate& c = cands[j];
      float score = 0.0f;
      const float hz = glm::dot(glm::vec3(c.rows[2]), p) + c.rows[2].w;
      if (hz > 0.0f) {
        const glm::vec3 d = p - c.center;
        const float cos_incidence = std::abs(glm::dot(normal, d)) / glm::length(d);
        score = cos_incidence / (hz * hz) * (c.width * c.height);
        const float u = (glm::dot(glm::vec3(c.rows[0]), p) + c.rows[0].w) / hz;
        const float v = (glm::dot(glm::vec3(c.rows[1]), p) + c.rows[1].w) / hz;
        const float tan_incidence =
            std::sqrt(std::max(0.0f, 1.0f - cos_incidence * cos_incidence)) /
            std::max(cos_incidence, 1e-6f);
        const bool sees_centroid = u >= 0.0f && v >= 0.0f && u <= c.width && v <= c.height &&
                                   VisibleIn(c, u, v, hz, static_cast<int32_t>(f), tan_incidence);
        if (sees_centroid) score += 1e30f;  // those first, by area among themselves
      }
      scored[j] = {-score, static_cast<int32_t>(j)};
    }
    std::sort(scored.begin(), scored.end());
    for (size_t r = 0; r < n; ++r) rank[f * n + scored[r].second] = static_cast<int32_t>(r);
  }
  return rank;
}

}  // namespace

bool RenderOptions::Validate(std::string* why) const {
  if (k < 1 || k > 64) {
    *why = "k (photos blended per pixel) must lie in [1, 64]";
    return false;
  }
  if (!(epsilon > 0.0f && epsilon < 1.0f)) {
    *why = "epsilon must lie in (0, 1)";
    return false;
  }
  if (!(depth_bias_pixels >= 0.0f && depth_bias_pixels <= 100.0f)) {
    *why = "depth bias must lie in [0, 100] depth-map pixels";
    return false;
  }
  if (subdivide < 1 || subdivide > 32) {
    *why = "subdivide (evaluation points per face edge) must lie in [1, 32]";
    return false;
  }
  if (preselect < 0 && preselect != kPreselectAuto) {
    *why = "preselect must be 0 (off), a cap >= 1, or auto";
    return false;
  }
  if (supersample < 1 || supersample > 4) {
    *why = "supersample must lie in [1, 4] subsamples per pixel and axis";
    return false;
  }
  return source.Validate(why);
}

int RenderOptions::PreselectCap() const {
  if (preselect != kPreselectAuto) return preselect;
  return std::max(4 * (k + 1), 16);
}

Renderer::Renderer(const TriangleMesh& mesh, RenderOptions options)
    : options_(std::move(options)), frame_(LocalFrameFor(mesh)), mesh_(LocalMesh::Make(mesh, frame_)) {
  std::string why;
  VDTM_CHECK_MSG(options_.Validate(&why), why);
}

const UndistortionMap* Renderer::MapFor(const Camera& camera) {
  if (IsPinholeModel(camera)) return nullptr;
  for (const auto& [known, map] : maps_) {
    if (SameCamera(known, camera)) return &map;
  }
  maps_.emplace_back(camera, UndistortionMap::Make(camera));
  return &maps_.back().second;
}

void Renderer::AddSource(const std::string& name, const Camera& camera,
                         const Rigid3d& cam_from_world, const FloatImage& photo_linear,
                         const FloatImage* validity) {
  AddSources({SourceInput{name, &camera, cam_from_world, &photo_linear, validity}});
}

void Renderer::AddSources(const std::vector<SourceInput>& inputs) {
  // Undistortion maps first (serially: one per distinct camera, each parallel inside), so the
  // parallel preparation below only reads the cache.
  std::vector<const UndistortionMap*> maps(inputs.size(), nullptr);
  for (size_t i = 0; i < inputs.size(); ++i) {
    VDTM_CHECK(inputs[i].camera != nullptr && inputs[i].photo_linear != nullptr);
    maps[i] = MapFor(*inputs[i].camera);  // maps_ is a deque: the pointers stay valid
  }

  const size_t first = sources_.size();
  sources_.resize(first + inputs.size());
  // PrepareSourceView only aborts (VDTM_CHECK) on broken invariants; it throws nothing, so no
  // exception can leave the parallel region.
  tbb::parallel_for(size_t{0}, inputs.size(), [&](size_t i) {
    const SourceInput& in = inputs[i];
    sources_[first + i] = PrepareSourceView(in.name, *in.camera, in.cam_from_world,
                                            *in.photo_linear, in.validity, maps[i], mesh_,
                                            frame_, options_.source);
  });
}

RenderResult Renderer::Render(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                              const std::vector<bool>& enabled) const {
  RenderResult result;
  Render(intrinsics, cam_from_world, enabled, &result);
  return result;
}

void Renderer::Render(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                      const std::vector<bool>& enabled, RenderResult* out) const {
  VDTM_CHECK(enabled.empty() || enabled.size() == sources_.size());
  const int s = options_.supersample;
  if (s == 1) {
    RenderAtSize(intrinsics, cam_from_world, enabled, out);
    return;
  }
  // The fine frame's pixel grid subdivides the output's: pixel coordinates scale by s.
  RenderResult fine;
  RenderAtSize(intrinsics.Resized(intrinsics.width * s, intrinsics.height * s), cam_from_world,
               enabled, &fine);
  BoxDownsample(fine, s, out);
  Rasterize(mesh_, ViewCamera::Make(intrinsics, cam_from_world, frame_), GBufferContents::kFull,
            &out->gbuffer);
}

void Renderer::RenderAtSize(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                            const std::vector<bool>& enabled, RenderResult* out) const {
  const ViewCamera virtual_camera = ViewCamera::Make(intrinsics, cam_from_world, frame_);

  std::vector<Candidate> candidates;
  candidates.reserve(sources_.size());
  for (size_t s = 0; s < sources_.size(); ++s) {
    if (!enabled.empty() && !enabled[s]) continue;
    candidates.push_back(MakeCandidate(sources_[s], static_cast<int32_t>(s), options_));
  }
  if (options_.blend == BlendMode::kNearestPhoto && !candidates.empty()) {
    size_t nearest = 0;
    float nearest_distance = std::numeric_limits<float>::infinity();
    for (size_t j = 0; j < candidates.size(); ++j) {
      const float distance = glm::length(candidates[j].center - virtual_camera.center);
      if (distance < nearest_distance) {
        nearest_distance = distance;
        nearest = j;
      }
    }
    candidates = {candidates[nearest]};
  }
  std::vector<int32_t> face_rank;
  if (options_.blend == BlendMode::kBestPerFace) face_rank = RankPhotosPerFace(mesh_, candidates);

  RenderResult& result = *out;
  Rasterize(mesh_, virtual_camera, GBufferContents::kFull, &result.gbuffer);
  std::optional<InterpolatedWeights> interpolated;
  if (options_.blend == BlendMode::kViewDependent) {
    const std::vector<size_t> keep = PreselectCandidates(
        candidates, result.gbuffer, virtual_camera.center, options_, options_.PreselectCap());
    if (keep.size() < candidates.size()) {
      std::vector<Candidate> kept;
      kept.reserve(keep.size());
      for (size_t j : keep) kept.push_back(candidates[j]);
      candidates = std::move(kept);
    }
    if (options_.weights != WeightMode::kPixel) {
      interpolated = InterpolatedWeights::Build(candidates, mesh_, result.gbuffer,
                                                virtual_camera.center, options_);
    }
  }
  Composite(candidates, mesh_, result.gbuffer, virtual_camera.center,
            static_cast<float>(std::sqrt(intrinsics.fx * intrinsics.fy)), options_, face_rank,
            &result, interpolated ? &*interpolated : nullptr);
  if (options_.fill_holes) {
    FillHoles(result.gbuffer.face_id, &result.color, &result.state);
    for (size_t i = 0; i < result.state.size(); ++i) {
      if (result.state[i] == PixelState::kFilled) result.color.data[4 * i + 3] = 1.0f;
    }
  }
}

}  // namespace vdtm
