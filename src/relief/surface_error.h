// How far a proxy's surface is from the true one, as the photos see it: per registered photo
// (its ideal pinhole, at most `max_size` pixels on its larger side), every pixel where the true
// mesh and each compared mesh show surface and the photo is not masked (the synthetic tree is
// masked or painted blue), the distance between the two surfaces along the pixel's ray, in world
// units and in photo pixels (that distance over the world size of one photo pixel at the true
// depth, f / z: what a sideways view of the error would show).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "importers/project.h"

namespace vdtm {

struct SurfaceErrorStats {
  size_t pixels = 0;
  double median = 0.0, p90 = 0.0;        // world units along the ray
  double median_px = 0.0, p90_px = 0.0;  // photo pixels
};

struct SurfaceErrorTable {
  // Per compared mesh: over every compared pixel, and over the relief pixels (where the first
  // mesh, the proxy, is more than one photo pixel off the truth).
  std::vector<SurfaceErrorStats> all, relief;
  std::string Describe(const std::vector<std::string>& names) const;  // a markdown table
};

// `truth_faces` (empty: all) restricts the comparison to pixels whose nearest true face is flagged
// (one material of the synthetic scene: its glossy panes).
SurfaceErrorTable CompareWithTruth(const Project& project, const TriangleMesh& truth,
                                   const std::vector<const TriangleMesh*>& meshes, int max_size = 640,
                                   const std::vector<uint8_t>& truth_faces = {});

}  // namespace vdtm
