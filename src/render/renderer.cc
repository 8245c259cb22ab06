#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <utility>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "render/compositor.h"
#include "render/environment.h"
#include "render/preselect.h"
#include "render/supersample.h"
#include "render/vertex_weights.h"

namespace vdtm {
namespace {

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
                                   VisibleIn(c, p, u, v, hz, static_cast<int32_t>(f), tan_incidence);
        if (sees_centroid) score += 1e30f;  // those first, by area among themselves
      }
      scored[j] = {-score, static_cast<int32_t>(j)};
    }
    std::sort(scored.begin(), scored.end());
    for (size_t r = 0; r < n; ++r) rank[f * n + scored[r].second] = static_cast<int32_t>(r);
  }
  return rank;
}

// The enabled sources at their coarsest depth level; for the nearest-photo blend only the one
// nearest the virtual camera.
std::vector<Candidate> CoarseCandidates(const std::deque<SourceView>& views,
                                        const std::vector<bool>& enabled,
                                        const RenderOptions& options, const glm::vec3& eye) {
  std::vector<Candidate> candidates;
  candidates.reserve(views.size());
  for (size_t s = 0; s < views.size(); ++s) {
    if (!enabled.empty() && !enabled[s]) continue;
    candidates.push_back(MakeCoarseCandidate(views[s], static_cast<int32_t>(s), options));
  }
  if (options.blend == BlendMode::kNearestPhoto && !candidates.empty()) {
    size_t nearest = 0;
    float nearest_distance = std::numeric_limits<float>::infinity();
    for (size_t j = 0; j < candidates.size(); ++j) {
      const float distance = glm::length(candidates[j].center - eye);
      if (distance < nearest_distance) {
        nearest_distance = distance;
        nearest = j;
      }
    }
    candidates = {candidates[nearest]};
  }
  return candidates;
}

// The candidates best first by preselection's ranking (preselect.h); all, in order, for the
// baselines.
std::vector<size_t> RankedByPreselection(const std::vector<Candidate>& candidates, const GBuffer& g,
                                         const glm::vec3& eye, const RenderOptions& options) {
  if (options.blend == BlendMode::kViewDependent) {
    return RankCandidates(candidates, g, eye, options, options.PreselectCap());
  }
  std::vector<size_t> ranked(candidates.size());
  std::iota(ranked.begin(), ranked.end(), size_t{0});
  return ranked;
}

// The candidates the caller's presence (per source) keeps, each given its presence, the most
// present first (ties in order).
std::vector<size_t> RankedByPresence(const std::vector<float>& presence, std::vector<Candidate>* candidates) {
  std::vector<size_t> ranked;
  for (size_t j = 0; j < candidates->size(); ++j) {
    Candidate& c = (*candidates)[j];
    c.presence = presence[c.source];
    if (c.presence > 0.0f) ranked.push_back(j);
  }
  std::stable_sort(ranked.begin(), ranked.end(),
                   [&](size_t a, size_t b) { return (*candidates)[a].presence > (*candidates)[b].presence; });
  return ranked;
}

// Only the candidates `ranked` names stay, in their order.
void KeepRanked(std::vector<size_t>* ranked, std::vector<Candidate>* candidates) {
  std::vector<size_t> keep = *ranked;
  std::sort(keep.begin(), keep.end());
  if (keep.size() < candidates->size()) {
    std::vector<Candidate> kept;
    kept.reserve(keep.size());
    for (size_t j : keep) kept.push_back((*candidates)[j]);
    // ranked now indexes into the kept list.
    for (size_t& r : *ranked) r = static_cast<size_t>(std::lower_bound(keep.begin(), keep.end(), r) - keep.begin());
    *candidates = std::move(kept);
  }
}

// Keeps, in their order, the candidates (and their levels) whose sources fit `room`, taken best
// first by `ranked` and never fewer than `minimum`; returns how many are left out.
int DropForBudget(const std::deque<SourceView>& views, const std::vector<size_t>& ranked,
                  size_t room, size_t minimum, std::vector<Candidate>* candidates,
                  std::vector<int>* levels) {
  size_t bytes = 0, keep_count = 0;
  for (size_t r : ranked) {
    const SourceView& v = views[(*candidates)[r].source];
    const size_t need = v.BytesFrom((*levels)[r]) - v.BytesFrom(v.color_levels());
    if (keep_count >= minimum && bytes + need > room) break;
    bytes += need;
    ++keep_count;
  }
  if (keep_count >= ranked.size()) return 0;
  std::vector<size_t> keep(ranked.begin(), ranked.begin() + keep_count);
  std::sort(keep.begin(), keep.end());
  std::vector<Candidate> kept;
  std::vector<int> kept_levels;
  for (size_t j : keep) {
    kept.push_back((*candidates)[j]);
    kept_levels.push_back((*levels)[j]);
  }
  *candidates = std::move(kept);
  *levels = std::move(kept_levels);
  return static_cast<int>(ranked.size() - keep_count);
}

// Hole filling on the surface pixels no photo saw; the filled ones become opaque.
void FillSurfaceHoles(const LocalMesh& mesh, const RenderOptions& options, RenderResult* out) {
  RenderResult& result = *out;
  FillHoles(result.gbuffer.face_id, &result.color, &result.state,
            FillDepthLimit(result.color.width, result.color.height, options.fill_limit),
            mesh.face_region.empty() ? nullptr : &mesh.face_region);
  for (size_t i = 0; i < result.state.size(); ++i) {
    if (result.state[i] == PixelState::kFilled) result.color.data[4 * i + 3] = 1.0f;
  }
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
  if (!(fill_limit >= 0.0 && fill_limit <= 1.0)) {
    *why = "fill limit must lie in [0, 1] (a fraction of the frame diagonal)";
    return false;
  }
  return source.Validate(why);
}

int RenderOptions::PreselectCap() const {
  if (preselect != kPreselectAuto) return preselect;
  return std::max(4 * (k + 1), 16);
}

Renderer::Renderer(const TriangleMesh& mesh, RenderOptions options, SourceStoreOptions store)
    : options_(std::move(options)),
      frame_(LocalFrameFor(mesh)),
      mesh_(LocalMesh::Make(mesh, frame_)),
      store_(std::make_unique<SourceStore>(std::move(store))) {
  std::string why;
  VDTM_CHECK_MSG(options_.Validate(&why), why);
  if (options_.fill_holes) mesh_.face_region = PlanarRegions(mesh);
  for (const glm::vec3& v : mesh_.vertices) mesh_radius_ = std::max(mesh_radius_, glm::length(v));
  SourceKeyHasher key;
  key.AddString("proxy");
  key.AddValue(frame_.origin);
  key.Add(mesh_.vertices.data(), sizeof(glm::vec3) * mesh_.vertices.size());
  key.Add(mesh_.faces.data(), sizeof(mesh_.faces[0]) * mesh_.faces.size());
  mesh_key_ = key.Finish();
}

void Renderer::AddToKey(const Camera& camera, const Rigid3d& cam_from_world,
                        SourceKeyHasher* key) const {
  key->AddString("camera");
  key->AddValue(static_cast<int>(camera.model));
  key->AddValue(camera.width);
  key->AddValue(camera.height);
  key->Add(camera.params.data(), sizeof(double) * camera.params.size());
  key->AddString("pose");
  const glm::dvec3 t = cam_from_world.translation;
  const glm::dquat q = cam_from_world.rotation;
  key->AddValue(t);
  key->AddValue(q);
  key->AddValue(mesh_key_);
  key->AddString("options");
  const SourceViewOptions& o = options_.source;
  key->AddValue(o.feather_fraction);
  key->AddValue(o.feather_silhouettes);
  key->AddValue(o.depth_map_scale);
  key->AddValue(o.mipmaps);
  // o.precision: the storage it resolves to is in the content key (ProjectPhotoContentKey).
  key->AddValue(kPreselectDepthSize);
}

SourceView Renderer::ShellOf(const std::string& name, const Camera& camera,
                            const Rigid3d& cam_from_world) const {
  SourceView shell;
  shell.name = name;
  shell.camera = ViewCamera::Make(IdealPinholeOf(camera), cam_from_world, frame_);
  shell.face_planes = mesh_.face_planes;
  shell.short_face_ids = UsesShortFaceIds(mesh_.faces.size());
  return shell;
}

bool Renderer::AddCachedSource(const std::string& name, const Camera& camera,
                               const Rigid3d& cam_from_world, const SourceKey& key,
                               std::string* why) {
  return store_->AddCached(ShellOf(name, camera, cam_from_world), key, why);
}

void Renderer::AddCachedShell(SourceView shell, const SourceKey& key) {
  store_->AddShell(std::move(shell), key);
}

SourceView Renderer::PrepareSource(const std::string& name, const Camera& camera,
                                   const Rigid3d& cam_from_world, const Image8& photo,
                                   const std::vector<uint8_t>& validity) {
  const UndistortionMap* map = MapFor(camera);
  return PrepareSourceView(name, camera, cam_from_world, photo, validity, map, mesh_, frame_,
                           options_.source);
}

SourceView Renderer::PrepareSource(const std::string& name, const Camera& camera,
                                   const Rigid3d& cam_from_world, const HalfImage& photo,
                                   const std::vector<uint8_t>& validity) {
  const UndistortionMap* map = MapFor(camera);
  return PrepareSourceView(name, camera, cam_from_world, photo, validity, map, mesh_, frame_,
                           options_.source);
}

void Renderer::AddPreparedSource(SourceView view, const std::optional<SourceKey>& key) {
  store_->Add(std::move(view), key);
}

const UndistortionMap* Renderer::MapFor(const Camera& camera) {
  if (IsPinholeModel(camera)) return nullptr;
  std::lock_guard<std::mutex> lock(*maps_mutex_);
  for (const auto& [known, map] : maps_) {
    if (SameCalibration(known, camera)) return &map;
  }
  maps_.emplace_back(camera, UndistortionMap::Make(camera));
  return &maps_.back().second;
}

void Renderer::RetainUndistortionMaps(const std::vector<const Camera*>& cameras) {
  std::lock_guard<std::mutex> lock(*maps_mutex_);
  std::deque<std::pair<Camera, UndistortionMap>> kept;
  for (auto& entry : maps_) {
    const bool wanted = std::any_of(cameras.begin(), cameras.end(), [&](const Camera* c) {
      return SameCalibration(*c, entry.first);
    });
    if (wanted) kept.push_back(std::move(entry));
  }
  maps_.swap(kept);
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

  std::vector<SourceView> prepared(inputs.size());
  // PrepareSourceView only aborts (VDTM_CHECK) on broken invariants; it throws nothing, so no
  // exception can leave the parallel region.
  tbb::parallel_for(size_t{0}, inputs.size(), [&](size_t i) {
    const SourceInput& in = inputs[i];
    prepared[i] = PrepareSourceView(in.name, *in.camera, in.cam_from_world, *in.photo_linear,
                                    in.validity, maps[i], mesh_, frame_, options_.source);
  });
  for (SourceView& view : prepared) store_->Add(std::move(view), std::nullopt);
}

ExposureEstimate Renderer::CompensateExposure(const std::vector<SourceKey>& source_keys) {
  const size_t n = sources().size();
  if (!options_.exposure) {
    exposure_gains_.assign(n, glm::vec3(1.0f));
    ExposureEstimate none;
    none.gains = exposure_gains_;
    return none;
  }
  std::optional<std::filesystem::path> file;
  std::vector<std::string> names;
  for (const SourceView& v : sources()) names.push_back(v.name);
  if (store_->has_cache() && source_keys.size() == n) {
    const SourceKey key = ExposureKey(source_keys, options_);
    file = ExposureCachePath(store_->options().cache_dir, key);
    ExposureEstimate cached;
    std::string why;
    if (ReadExposureFile(*file, key, names, &cached.gains, &why)) {
      cached.from_cache = true;
      exposure_gains_ = cached.gains;
      return cached;
    }
  }
  ExposureEstimate estimate = EstimateExposure(*store_, options_);
  if (file) WriteExposureFile(*file, ExposureKey(source_keys, options_), names, estimate.gains);
  exposure_gains_ = estimate.gains;
  return estimate;
}

void Renderer::SetExposureGains(std::vector<glm::vec3> gains) {
  VDTM_CHECK(gains.size() == sources().size());
  for (const glm::vec3& g : gains) VDTM_CHECK(g.r > 0.0f && g.g > 0.0f && g.b > 0.0f);
  exposure_gains_ = std::move(gains);
}

RenderResult Renderer::Render(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                              const std::vector<bool>& enabled) const {
  RenderResult result;
  Render(intrinsics, cam_from_world, enabled, &result);
  return result;
}

void Renderer::Render(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                      const std::vector<bool>& enabled, RenderResult* out,
                      const std::vector<float>& presence) const {
  VDTM_CHECK(enabled.empty() || enabled.size() == sources().size());
  VDTM_CHECK(presence.empty() || presence.size() == sources().size());
  const int s = options_.supersample;
  if (s == 1) {
    RenderAtSize(intrinsics, cam_from_world, enabled, presence, out);
    return;
  }
  // The fine frame's pixel grid subdivides the output's: pixel coordinates scale by s.
  RenderResult fine;
  RenderAtSize(intrinsics.Resized(intrinsics.width * s, intrinsics.height * s), cam_from_world,
               enabled, presence, &fine);
  BoxDownsample(fine, s, out);
  if (!fine.environment.data.empty()) out->environment = BoxDownsampleImage(fine.environment, s);
  out->dropped_for_budget = fine.dropped_for_budget;
  Rasterize(mesh_, ViewCamera::Make(intrinsics, cam_from_world, frame_), GBufferContents::kFull,
            &out->gbuffer);
}

std::vector<int32_t> Renderer::Preselect(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                                         const std::vector<bool>& enabled) const {
  VDTM_CHECK(enabled.empty() || enabled.size() == sources().size());
  const int s = options_.supersample;
  const ViewCamera virtual_camera = ViewCamera::Make(
      s == 1 ? intrinsics : intrinsics.Resized(intrinsics.width * s, intrinsics.height * s), cam_from_world, frame_);
  const std::vector<Candidate> candidates = CoarseCandidates(sources(), enabled, options_, virtual_camera.center);
  std::vector<int32_t> kept;
  if (options_.blend != BlendMode::kViewDependent) {
    for (const Candidate& c : candidates) kept.push_back(c.source);
    return kept;
  }
  GBuffer g;
  Rasterize(mesh_, virtual_camera, GBufferContents::kFull, &g);
  for (size_t j : PreselectCandidates(candidates, g, virtual_camera.center, options_, options_.PreselectCap())) {
    kept.push_back(candidates[j].source);
  }
  return kept;
}

void Renderer::RenderAtSize(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                            const std::vector<bool>& enabled, const std::vector<float>& presence,
                            RenderResult* out) const {
  const ViewCamera virtual_camera = ViewCamera::Make(intrinsics, cam_from_world, frame_);

  // Candidates first test visibility at the coarsest depth level (always resident); those the
  // frame keeps are then made resident from the finest level it samples, and rebuilt on it.
  const std::deque<SourceView>& views = sources();
  std::vector<Candidate> candidates =
      CoarseCandidates(views, enabled, options_, virtual_camera.center);

  RenderResult& result = *out;
  Rasterize(mesh_, virtual_camera, GBufferContents::kFull, &result.gbuffer);
  // The photos the frame keeps, best first (preselection's ranking, or the caller's presence),
  // and the finest level it samples of each.
  std::vector<size_t> ranked =
      presence.empty() ? RankedByPreselection(candidates, result.gbuffer, virtual_camera.center, options_)
                       : RankedByPresence(presence, &candidates);
  KeepRanked(&ranked, &candidates);
  const float virtual_focal = static_cast<float>(std::sqrt(intrinsics.fx * intrinsics.fy));
  std::vector<int> levels =
      FinestLevels(candidates, result.gbuffer, virtual_camera.center, virtual_focal, options_);
  // Within the memory budget: when the kept photos do not fit at their levels, the least useful
  // ones (last in the ranking) are left out, down to k + 1 (fewer would change the blend's
  // weights everywhere); the frame counts them (RenderResult::dropped_for_budget).
  const size_t minimum = static_cast<size_t>(options_.k + 1);
  out->dropped_for_budget =
      DropForBudget(views, ranked, store_->SourceBytesAvailable(), minimum, &candidates, &levels);
  std::vector<std::pair<int32_t, int>> requests;
  requests.reserve(candidates.size());
  for (size_t j = 0; j < candidates.size(); ++j) requests.push_back({candidates[j].source, levels[j]});
  const SourceStore::Lease lease = store_->Acquire(requests);
  for (size_t j = 0; j < candidates.size(); ++j) {
    const float kept_presence = candidates[j].presence;
    candidates[j] = MakeCandidate(views[candidates[j].source], candidates[j].source, options_, levels[j]);
    candidates[j].presence = kept_presence;
    if (static_cast<size_t>(candidates[j].source) < exposure_gains_.size()) candidates[j].correction = 1.0f / exposure_gains_[candidates[j].source];
  }

  std::vector<int32_t> face_rank;
  if (options_.blend == BlendMode::kBestPerFace) face_rank = RankPhotosPerFace(mesh_, candidates);

  std::optional<InterpolatedWeights> interpolated;
  if (options_.blend == BlendMode::kViewDependent && options_.weights != WeightMode::kPixel) {
    interpolated = InterpolatedWeights::Build(candidates, mesh_, result.gbuffer,
                                              virtual_camera.center, options_);
  }
  Composite(candidates, mesh_, result.gbuffer, virtual_camera.center, virtual_focal, options_, face_rank,
            &result, interpolated ? &*interpolated : nullptr);
  if (options_.fill_holes) FillSurfaceHoles(mesh_, options_, &result);
  if (options_.environment) {
    RenderEnvironment(candidates, virtual_camera, mesh_radius_, options_, result.state, &result.environment);
  }
}

}  // namespace vdtm
