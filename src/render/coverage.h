// How much of a photograph's frame the proxy covers (for `vdtm info`).
#pragma once

#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "geometry/rigid3.h"

namespace vdtm {

// Fraction in [0, 1] of the camera's frame covered by the mesh, rasterised on the camera's
// ideal pinhole (distortion ignored: for a distorted camera this is the fraction of the
// undistorted frame of the same focal length) at a resolution whose larger side is at most
// `max_dimension` pixels (<= 0: full resolution). 0 for an empty mesh or a mesh behind the camera.
double ProxyCoverageFraction(const Camera& camera, const Rigid3d& cam_from_world,
                             const TriangleMesh& mesh, int max_dimension);

}  // namespace vdtm
