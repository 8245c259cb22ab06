// Joining the kept primitives into a closed-looking block (Debevec 1996 §5: Façade's blocks share
// their edges): a wall that stops short of a neighbouring plane behind it (a convex corner), or
// pokes through it by a little, has that edge moved onto the planes' intersection line; walls
// reach down to the ground; the
// ground is extended under the cameras so that views from them have ground below.
#pragma once

#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "proxy/primitive.h"

namespace vdtm {

struct JoinOptions {
  glm::dvec3 up{0.0};          // unit
  double gap_fraction = 0.2;   // snap when the gap is below this fraction of the rectangle's size
  double min_gap = 0.0;        // ... or below this distance (world units)
  double ground_margin = 0.0;  // ground beyond everything, world units
};

// Ground and box faces stay put; planes move their edges. Same frame as `camera_centers`.
void JoinPrimitives(const JoinOptions& options, const std::vector<glm::dvec3>& camera_centers,
                    std::vector<ProxyPrimitive>* primitives);

// Moves one edge of `rect` onto its intersection line with `plane` when that line runs along the
// edge (within 10°), lies within `gap` beyond the edge or `gap` inside it, and `reaches` says the
// other surface gets to the line there. Returns whether the rectangle changed.
bool SnapEdgeToPlane(const Plane& plane, double gap, bool extend_only,
                     const std::function<bool(const glm::dvec3&)>& reaches, Rectangle* rect);

}  // namespace vdtm
