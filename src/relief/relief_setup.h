// What model-based stereo decides before it searches (relief.h, stages 2, 3 and 5's targets).
#pragma once

#include <cstddef>
#include <vector>

#include "geometry/mesh.h"
#include "render/rasterizer.h"
#include "render/view_geometry.h"
#include "relief/stereo_view.h"
#include "scene/reconstruction.h"

namespace vdtm {

struct ReliefBandEstimate {
  double band = 0.0;          // |ln(z / z_proxy)| to search
  size_t observations = 0;    // sparse observations it rests on
};

// The search band from the data: each sparse point's depth in each photo that observed it,
// relative to the proxy's depth at that pixel, as |ln(z / z_proxy)|; observations farther than
// ln 2 off the proxy are of other things (a tree, the background) and left out. The band is
// twice the 95th percentile of the rest, within [0.01, 0.2]; 0.05 without observations. The
// proxy's depth is rasterised at each photo's coarsest level (`shells`), a photo at a time.
ReliefBandEstimate ReliefBand(const Reconstruction& model, const std::vector<StereoShell>& shells,
                              const LocalMesh& mesh, const LocalFrame& frame);

// Up to `count` photos to compare with `key`: those that see the key's middle surface point (the
// median proxy depth along its optical axis, StereoShell::middle) inside their frame, from an
// angle between 2 and 40 degrees to the key's ray there, nearest 10 degrees first.
std::vector<int> SelectNeighbours(const std::vector<StereoShell>& shells, int key, int count);

// Per proxy face, the world size of a finest-level pixel where a photo sees the face closest
// (the minimum over photos and over a 5 x 5 grid of points on the face that land in its frame
// in front of it); +inf where no photo sees it.
std::vector<double> FaceFootprints(const TriangleMesh& proxy, const std::vector<StereoShell>& shells,
                                   const LocalFrame& frame);

}  // namespace vdtm
