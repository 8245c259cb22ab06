// View-dependent texture mapping of a novel view (Debevec 1996, "Modeling and Rendering
// Architecture from Photographs", ch. 6; Debevec, Yu, Borshukov 1998; Buehler et al. 2001,
// "Unstructured Lumigraph Rendering"). The algorithm, in the order Render() runs it:
//
//   once per photo    PrepareSourceView: 8-bit (or half-float) pinhole image with the feather weight, mip
//                     levels, depth maps; kept by a SourceStore (source_store.h) within a
//                     memory budget, prepared once into a disk cache (source_cache.h)
//   per frame         Rasterize the proxy from the virtual camera -> G-buffer;
//                     PreselectCandidates (preselect.h): the photos the frame may use, capped
//                     (or the caller's, with a presence each: video/path_photo_sets.h);
//                     FinestLevels (preselect.h): the finest mip level the frame samples of
//                     each, which the store makes resident for the frame
//   per face (option) the selection at a few points per seen face (vertex_weights.h), which
//                     the pixels then interpolate instead of the per-pixel selection below
//   per pixel         for every candidate photo: project the surface point, check frame and
//                     side, score its fitness D (fitness.h); walk the candidates by increasing D,
//                     keep those that pass the depth-map visibility test and whose feather is
//                     not 0 until their feathers add up to k+1 (so a masked photo leaves its
//                     slot to the next, and one at the edge of its support fades out of the
//                     count: the weights are continuous there); weight them by ULR's falloff
//                     below the threshold where the count reaches k+1, times the feather;
//                     normalise
//   per frame         FillHoles (thesis §6.5.3) on surface pixels no photo saw; with
//                     supersampling, the box filter down to the output size (supersample.h)
//
// All geometry is in a frame re-centred on the proxy (view_geometry.h). Rows are blended in
// parallel (TBB); each pixel depends only on the inputs, so output is deterministic.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include "core/image.h"
#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "geometry/rigid3.h"
#include "render/compositor.h"
#include "render/exposure.h"
#include "render/rasterizer.h"
#include "render/render_options.h"
#include "render/source_cache.h"
#include "render/source_store.h"
#include "render/source_view.h"
#include "render/view_geometry.h"

namespace vdtm {

class Renderer {
 public:
  // Throws nothing; VDTM_CHECKs that `options` validate (callers validate user options first).
  // `store`: the sources' memory budget and disk cache (none by default: every source stays
  // resident).
  Renderer(const TriangleMesh& mesh, RenderOptions options, SourceStoreOptions store = {});

  const RenderOptions& options() const { return options_; }
  const LocalFrame& frame() const { return frame_; }
  const LocalMesh& mesh() const { return mesh_; }

  // Prepares a photograph and adds it as source number sources().size(). `photo_linear` is RGB
  // at the camera's size; `validity` (1 channel, 1 = usable) may be null. Distorted cameras are
  // resampled through a map cached per distinct camera. Not thread-safe; see AddSources.
  void AddSource(const std::string& name, const Camera& camera, const Rigid3d& cam_from_world,
                 const FloatImage& photo_linear, const FloatImage* validity);

  struct SourceInput {
    std::string name;
    const Camera* camera = nullptr;
    Rigid3d cam_from_world;
    const FloatImage* photo_linear = nullptr;
    const FloatImage* validity = nullptr;
  };
  // Prepares many photographs in parallel, in order.
  void AddSources(const std::vector<SourceInput>& inputs);

  const std::deque<SourceView>& sources() const { return store_->views(); }
  const SourceStore& store() const { return *store_; }
  SourceStore& store() { return *store_; }

  // Adds to `key` what determines a prepared source besides its photo's and mask's content
  // (which the caller adds): the camera, the pose, the proxy and the preparation options.
  void AddToKey(const Camera& camera, const Rigid3d& cam_from_world, SourceKeyHasher* key) const;
  // Adds the source from the cache if it holds `key`; false (and the reason) otherwise.
  bool AddCachedSource(const std::string& name, const Camera& camera,
                       const Rigid3d& cam_from_world, const SourceKey& key, std::string* why);
  // Prepares a photo decoded as 8-bit sRGB (source_view.h). Thread-safe.
  SourceView PrepareSource(const std::string& name, const Camera& camera,
                           const Rigid3d& cam_from_world, const Image8& photo,
                           const std::vector<uint8_t>& validity);
  // Prepares a photo of more than 8 bits decoded as linear half floats (TexelFormat::kHalf).
  SourceView PrepareSource(const std::string& name, const Camera& camera,
                           const Rigid3d& cam_from_world, const HalfImage& photo,
                           const std::vector<uint8_t>& validity);
  // Adds a prepared source as number sources().size(); with a key, the store caches it.
  void AddPreparedSource(SourceView view, const std::optional<SourceKey>& key);
  // Drops the undistortion maps (8 bytes per pinhole pixel, one per distinct distorted camera,
  // made when a photo of that camera is prepared) of every camera not in `cameras`: a capture
  // with a camera per photo, as COLMAP makes by default, would otherwise keep one per photo.
  // Not thread-safe with preparing.
  void RetainUndistortionMaps(const std::vector<const Camera*>& cameras);
  size_t undistortion_maps() const { return maps_.size(); }
  // The shell of a source (name and camera set, no levels), for ReadSourceShell.
  SourceView ShellOf(const std::string& name, const Camera& camera, const Rigid3d& cam_from_world) const;
  // Adds a shell read from the cache file of `key`.
  void AddCachedShell(SourceView shell, const SourceKey& key);

  // Exposure compensation (exposure.h). Estimates every source's gain per channel, or reads it
  // from the store's cache when `source_keys` (every source's key, in order) are given and the
  // file of their ExposureKey exists; writes it there otherwise. Later frames divide each
  // sample by its photo's gain. With options().exposure false, sets every gain to 1.
  ExposureEstimate CompensateExposure(const std::vector<SourceKey>& source_keys = {});
  // Sets the gains (one per source, each channel > 0) directly.
  void SetExposureGains(std::vector<glm::vec3> gains);
  // Per source; empty until CompensateExposure or SetExposureGains (all 1).
  const std::vector<glm::vec3>& exposure_gains() const { return exposure_gains_; }

  // Renders the view of an ideal pinhole camera. A photo's own camera gives back the photo
  // times its correction (1 / its exposure gain): exactly the photo only where that gain is 1. `enabled` (one flag per source, or empty for
  // all) selects the sources, e.g. to leave a photo out.
  RenderResult Render(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                      const std::vector<bool>& enabled = {}) const;
  // The same into `out`, reusing its memory: a sequence of frames allocates nothing after the
  // first (fresh pages cost more than the blending itself on some machines), except with
  // supersampling: options().supersample = s > 1 renders s times the size into a fresh buffer
  // and box-filters it down (supersample.h); `out`'s G-buffer is then the proxy sampled at the
  // output's pixel centres.
  // `presence` (one per source, or empty): the frame's photos fixed by the caller instead of by
  // preselection, each holding its presence's share of a blend slot and weighted by it
  // (Candidate::presence), those at 0 not at all; so a path can fade photos in and out of its
  // frames' sets (video/path_photo_sets.h).
  void Render(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
              const std::vector<bool>& enabled, RenderResult* out,
              const std::vector<float>& presence = {}) const;
  // The sources preselection keeps for this view (increasing; every enabled one when it keeps
  // all): the photos Render blends from without `presence`.
  std::vector<int32_t> Preselect(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                                 const std::vector<bool>& enabled = {}) const;

 private:
  // One frame at the intrinsics' own size (Render without supersampling).
  void RenderAtSize(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                    const std::vector<bool>& enabled, const std::vector<float>& presence,
                    RenderResult* out) const;

  const UndistortionMap* MapFor(const Camera& camera);

  RenderOptions options_;
  LocalFrame frame_;
  LocalMesh mesh_;
  SourceKey mesh_key_;  // the proxy as the sources were prepared on it
  float mesh_radius_ = 0.0f;  // of the proxy about the local origin (its bounding-box centre)
  std::unique_ptr<SourceStore> store_;
  std::unique_ptr<std::mutex> maps_mutex_ = std::make_unique<std::mutex>();
  std::deque<std::pair<Camera, UndistortionMap>> maps_;  // one per distinct camera
  std::vector<glm::vec3> exposure_gains_;
};

}  // namespace vdtm
