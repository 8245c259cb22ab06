// A candidate piece of the proxy: a bounded plane (a wall, a roof, the ground) or an oriented box
// (a whole block, Debevec 1996 §5.1), with what model selection needs to know about it.
#pragma once

#include <string>
#include <vector>

#include "proxy/proxy_geometry.h"

namespace vdtm {

enum class PrimitiveKind { kPlane, kGround, kBox };

struct ProxyPrimitive {
  PrimitiveKind kind = PrimitiveKind::kPlane;
  std::string name;    // "ground", "plane 3", "box": how the report refers to it
  Plane plane;         // plane, ground: the fitted plane, normal towards the cameras
  Rectangle rect;      // plane, ground: its bounds; rect.Normal() == plane.normal
  OrientedBox box;     // box
  std::vector<uint32_t> inliers;  // the points it was fitted to (indices into ProxyInput::points)
  double support = 0.0;           // their total weight
  double rms = 0.0;               // their RMS distance to the primitive, world units

  // Free parameters the selection criterion charges: plane 3 + in-plane rectangle 4 (+1 for a
  // rectangle whose in-plane rotation is free); box 9; each also its mixing weight.
  int Parameters() const;
  double Distance(const glm::dvec3& point) const;
  double Area() const;  // where its points lie: a box's bottom face (axes[2] down) is left out
  // Surfaces to mesh: the rectangle, or the box's six faces.
  std::vector<Rectangle> Surfaces() const;
};

const char* PrimitiveKindName(PrimitiveKind kind);

}  // namespace vdtm
