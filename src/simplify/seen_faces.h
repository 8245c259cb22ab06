// Which faces of a proxy the photographs saw, and how finely they resolve it: the two things a
// big mesh (COLMAP's Poisson or Delaunay mesh: millions of faces, a closed back no camera looked
// at, far skirts) is reduced by before rendering (proxy_detail.h).
//
// Each photo's ideal pinhole view of the mesh is rasterised into face ids and depths (at most
// `max_dimension` pixels on its larger side). A face is seen when
//   (a) it is the nearest surface at some pixel of some photo (large faces, partly in view), or
//   (b) a corner or its centroid projects into some photo's frame, in front of the camera, with
//       a depth that agrees with that photo's depth map within `depth_tolerance_pixels`
//       (scale-free: z * tolerance / f, times (1 + tan(incidence)) as the render's depth test;
//       render_options.h) at the nearest texel or one of its 8 neighbours: faces smaller than a
//       pixel, which cover no pixel centre, are seen where their surface is.
// Faces that are behind other surface in every photo (the closed back of a Poisson mesh), or
// outside every frame (skirts), are not seen; a face with a corner on a visible edge (the back
// of a box where its sides are seen) is, as that corner is. A face no photo sees cannot change any photo's
// depth map, so dropping it changes no visibility test of the photos.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/mesh.h"
#include "scene/reconstruction.h"

namespace vdtm {

struct SeenFacesOptions {
  int max_dimension = 1024;             // raster size per photo (larger side), pixels
  double depth_tolerance_pixels = 1.5;  // in raster pixels, as the render's depth test
};

struct SeenFaces {
  std::vector<uint8_t> seen;  // per face of the mesh: 1 = some photo sees it
  size_t seen_count = 0;
  // The world size of one photo pixel where the photos see the surface closest: the minimum
  // over the registered photos of (nearest depth of the mesh in that photo) / (its focal length
  // in its own pixels, the smaller of fx and fy). A surface moved by d world units moves at most
  // d / pixel_footprint pixels in any photo (to first order, near the optical axis). +inf when
  // no photo sees the mesh.
  double pixel_footprint = 0.0;
};

// Every registered image of `model` looks at `mesh` (world coordinates).
SeenFaces FindSeenFaces(const TriangleMesh& mesh, const Reconstruction& model,
                        const SeenFacesOptions& options = {});

// `mesh` without the faces whose `keep` flag is 0, and without the vertices only they used;
// the kept faces keep their order.
TriangleMesh KeepFaces(const TriangleMesh& mesh, const std::vector<uint8_t>& keep);

}  // namespace vdtm
