#include "render/coverage.h"

#include "render/rasterizer.h"
#include "render/view_geometry.h"

namespace vdtm {

double ProxyCoverageFraction(const Camera& camera, const Rigid3d& cam_from_world,
                             const TriangleMesh& mesh, int max_dimension) {
  if (mesh.faces.empty() || camera.width == 0 || camera.height == 0) return 0.0;
  const LocalFrame frame = LocalFrameFor(mesh);
  const LocalMesh local = LocalMesh::Make(mesh, frame);
  const PinholeIntrinsics k = IdealPinholeOf(camera).FitWithin(max_dimension);
  const GBuffer g =
      Rasterize(local, ViewCamera::Make(k, cam_from_world, frame), GBufferContents::kDepthAndFace);
  return static_cast<double>(g.CoveredCount()) / (static_cast<double>(g.width) * g.height);
}

}  // namespace vdtm
