#include "proxy/primitive.h"

namespace vdtm {

int ProxyPrimitive::Parameters() const {
  switch (kind) {
    case PrimitiveKind::kBox: return 9 + 1;
    case PrimitiveKind::kPlane:
    case PrimitiveKind::kGround: return 3 + 4 + 1;
  }
  return 0;
}

double ProxyPrimitive::Distance(const glm::dvec3& point) const {
  return kind == PrimitiveKind::kBox ? box.SurfaceDistance(point) : rect.Distance(point);
}

double ProxyPrimitive::Area() const {
  // A box stands on the ground: its bottom face is never seen and holds no points, so the points'
  // density is spread over the other five faces only.
  if (kind == PrimitiveKind::kBox) return box.SurfaceArea() - 4.0 * box.half_size.x * box.half_size.y;
  return rect.Area();
}

std::vector<Rectangle> ProxyPrimitive::Surfaces() const {
  if (kind != PrimitiveKind::kBox) return {rect};
  const std::array<Rectangle, 6> faces = box.Faces();
  return std::vector<Rectangle>(faces.begin(), faces.end());
}

const char* PrimitiveKindName(PrimitiveKind kind) {
  switch (kind) {
    case PrimitiveKind::kPlane: return "plane";
    case PrimitiveKind::kGround: return "ground";
    case PrimitiveKind::kBox: return "box";
  }
  return "?";
}

}  // namespace vdtm
