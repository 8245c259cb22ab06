// Rasterising the proxy mesh from an ideal pinhole camera into a G-buffer (thesis §6.3: the
// novel view's surface points; §6.3.1: each photograph's depth map, the "shadow map").
//
// Method: each triangle is taken to the camera frame, clipped against the near plane z = near
// (in homogeneous clip space w is the camera depth z, so this is the w >= near clip), projected,
// and scanned with edge functions evaluated at pixel centres (x + 0.5, y + 0.5) with a top-left
// fill rule, so triangles sharing an edge cover each pixel exactly once. Depth is perspective
// correct by construction: for the triangle's plane n . P = d (camera frame) and the pixel ray
// r = ((x - cx)/fx, (y - cy)/fy, 1), the surface point is P = z r with z = d / (n . r), i.e. 1/z
// is affine in screen space (the reason perspective-correct interpolation divides by w,
// tinyrenderer's "our_gl" and every GPU). The position is then z r: the exact ray/plane hit.
//
// Both faces of a triangle are rasterised (no back-face culling): the proxy may be seen from
// either side and the visibility test needs both. Ties in depth go to the lower face id, so
// the result never depends on scheduling. Rows are processed in parallel bands (TBB).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "geometry/mesh.h"
#include "render/view_geometry.h"

namespace vdtm {

// The proxy in the local (re-centred) frame, float, with one unit normal per face (the
// counter-clockwise side; zero for degenerate faces, which are never rasterised).
struct LocalMesh {
  std::vector<glm::vec3> vertices;
  std::vector<std::array<uint32_t, 3>> faces;
  std::vector<glm::vec3> face_normals;
  // Each face's plane n . p = w (n = face_normals[f]; zero for a degenerate face), shared by the
  // copies of the mesh and the sources prepared on it: a face id and a ray give the depth of the
  // surface exactly (depth maps store face ids only; source_view.h).
  std::shared_ptr<const std::vector<glm::vec4>> face_planes;
  // The planar region of each face (PlanarRegions, geometry/mesh.h), for hole filling; empty
  // unless the user of the mesh computes it (Renderer does).
  std::vector<int32_t> face_region;

  static LocalMesh Make(const TriangleMesh& mesh, const LocalFrame& frame);
};

// The frame's origin for a mesh: its bounding-box centre.
LocalFrame LocalFrameFor(const TriangleMesh& mesh);

inline constexpr int32_t kNoFace = -1;

// Per pixel (row-major, row 0 at the top): camera depth z (> 0; +inf where empty) and the face
// id (kNoFace where empty); in full mode also the surface point in the local frame and the
// face's unit normal.
struct GBuffer {
  int width = 0;
  int height = 0;
  std::vector<float> depth;
  std::vector<int32_t> face_id;
  std::vector<glm::vec3> position;  // local frame; empty in depth-only mode
  std::vector<glm::vec3> normal;    // local frame; empty in depth-only mode

  size_t Index(int x, int y) const { return static_cast<size_t>(y) * width + x; }
  bool Covered(size_t i) const { return face_id[i] != kNoFace; }
  size_t CoveredCount() const;
};

enum class GBufferContents { kDepthAndFace, kFull };

// Rasterises `mesh` as seen by `camera` at the camera's intrinsic resolution. The near plane is
// scale-free: 1e-5 of the largest camera depth among the mesh's vertices.
GBuffer Rasterize(const LocalMesh& mesh, const ViewCamera& camera, GBufferContents contents);
// The same into `out`, reusing its memory (steady-state frames allocate nothing). In depth-only
// mode `out`'s position and normal are left as they were.
void Rasterize(const LocalMesh& mesh, const ViewCamera& camera, GBufferContents contents,
               GBuffer* out);

}  // namespace vdtm
