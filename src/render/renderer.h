// View-dependent texture mapping of a novel view (Debevec 1996, "Modeling and Rendering
// Architecture from Photographs", ch. 6; Debevec, Yu, Borshukov 1998; Buehler et al. 2001,
// "Unstructured Lumigraph Rendering"). The algorithm, in the order Render() runs it:
//
//   once per photo    PrepareSourceView: linear pinhole image, feather weight, depth map
//   per frame         Rasterize the proxy from the virtual camera -> G-buffer;
//                     PreselectCandidates (preselect.h): the photos the frame may use, capped
//   per face (option) the selection at a few points per seen face (vertex_weights.h), which
//                     the pixels then interpolate instead of the per-pixel selection below
//   per pixel         for every candidate photo: project the surface point, check frame and
//                     side, score its fitness D (fitness.h); walk the candidates by increasing D,
//                     keep the first k+1 that pass the depth-map visibility test; weight the k
//                     best by ULR's continuous falloff times the sample's feather; normalise
//   per frame         FillHoles (thesis §6.5.3) on surface pixels no photo saw; with
//                     supersampling, the box filter down to the output size (supersample.h)
//
// All geometry is in a frame re-centred on the proxy (view_geometry.h). Rows are blended in
// parallel (TBB); each pixel depends only on the inputs, so output is deterministic.
#pragma once

#include <cstdint>
#include <deque>
#include <utility>
#include <string>
#include <vector>

#include "core/image.h"
#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "geometry/rigid3.h"
#include "render/rasterizer.h"
#include "render/render_options.h"
#include "render/source_view.h"
#include "render/view_geometry.h"

namespace vdtm {

class Renderer {
 public:
  // Throws nothing; VDTM_CHECKs that `options` validate (callers validate user options first).
  Renderer(const TriangleMesh& mesh, RenderOptions options);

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

  const std::vector<SourceView>& sources() const { return sources_; }

  // Renders the view of an ideal pinhole camera. `enabled` (one flag per source, or empty for
  // all) selects the sources, e.g. to leave a photo out.
  RenderResult Render(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                      const std::vector<bool>& enabled = {}) const;
  // The same into `out`, reusing its memory: a sequence of frames allocates nothing after the
  // first (fresh pages cost more than the blending itself on some machines), except with
  // supersampling: options().supersample = s > 1 renders s times the size into a fresh buffer
  // and box-filters it down (supersample.h); `out`'s G-buffer is then the proxy sampled at the
  // output's pixel centres.
  void Render(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
              const std::vector<bool>& enabled, RenderResult* out) const;

 private:
  // One frame at the intrinsics' own size (Render without supersampling).
  void RenderAtSize(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                    const std::vector<bool>& enabled, RenderResult* out) const;

  const UndistortionMap* MapFor(const Camera& camera);

  RenderOptions options_;
  LocalFrame frame_;
  LocalMesh mesh_;
  std::vector<SourceView> sources_;
  std::deque<std::pair<Camera, UndistortionMap>> maps_;  // one per distinct camera
};

}  // namespace vdtm
