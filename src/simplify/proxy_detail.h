// Modelling only what the photographs resolve of a big proxy (COLMAP's Poisson or Delaunay mesh:
// millions of faces). The renderer rasterises the proxy once per frame and once per photo's depth
// map, so its cost follows the face count, while the photos resolve far less: a 1.3M-face mesh of
// the sample's surface made a 1280x720 fly-around 4.8 times slower than its 12-face proxy.
//
//   1. faces no photo sees are dropped (seen_faces.h: Poisson's closed back, far skirts);
//   2. the rest is simplified (mesh_simplify.h) within an error bound stated in pixels of the
//      photos: error_pixels times the world size of a photo pixel where the photos see the
//      surface closest (SeenFaces::pixel_footprint), so no photo sees the simplified surface
//      more than error_pixels away from the original. The default, 0.25 px, is 6 times below
//      the depth test's tolerance (RenderOptions::depth_bias_pixels, 1.5 depth-map pixels):
//      visibility is decided as on the full mesh;
//   3. the result is cached beside the prepared sources, keyed by the mesh's content, the
//      registered cameras and poses (what sees which face) and these options.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include "geometry/mesh.h"
#include "scene/reconstruction.h"
#include "simplify/seen_faces.h"

namespace vdtm {

struct ProxyDetailOptions {
  enum class Mode {
    kAuto,   // steps 1-2 within the pixel bound, for meshes above kAutoMinFaces faces
    kAll,    // the mesh as loaded, every face
    kFaces,  // steps 1-2 down to at most `faces` faces, the bound not applied (reported)
  };
  Mode mode = Mode::kAuto;
  size_t faces = 0;  // kFaces: the target, >= 1
  double error_pixels = 0.25;
  SeenFacesOptions seen;

  // Below this many faces depth maps store 2-byte face ids (source_view.h) and rasterising is
  // a small part of a frame: kAuto leaves such meshes as they are.
  static constexpr size_t kAutoMinFaces = 65535;

  bool Validate(std::string* why) const;
};

// Parses `--mesh-faces N|auto|all` into `options`; throws InputError naming the flag.
void ParseMeshFaces(const std::string& text, ProxyDetailOptions* options);

struct ProxyDetailReport {
  bool reduced = false;  // false: the mesh is the one loaded
  size_t faces_before = 0;
  size_t unseen_dropped = 0;  // step 1
  size_t faces_after = 0;
  size_t vertices_after = 0;
  double error_bound_pixels = 0.0;  // kAuto: the bound; kFaces: none (0)
  double error_pixels = 0.0;        // the simplifier's reported deviation, in photo pixels
  double error_world = 0.0;         // the same in world units
  double pixel_footprint = 0.0;     // world units per photo pixel (SeenFaces::pixel_footprint)
  bool cache_hit = false;
  std::filesystem::path cache_file;  // empty without a cache
  double seconds = 0.0;              // wall, finding seen faces and simplifying (or reading)

  // One line: "12,345,678 faces -> 1,234 seen -> 567 (error 0.11 px <= 0.25 px), cache hit".
  std::string Describe() const;
};

// Reduces `*mesh` (world coordinates, seen by the registered images of `model`) as `options`
// say. With a `cache_dir`, a result cached there under the same key is read instead, and a new
// one is written there (`<key>.proxy.ply` and `<key>.proxy.json`); throws InputError naming the
// file when that write fails.
ProxyDetailReport ReduceProxy(const ProxyDetailOptions& options, const Reconstruction& model,
                              const std::filesystem::path& cache_dir, TriangleMesh* mesh);

}  // namespace vdtm
