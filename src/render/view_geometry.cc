#include "render/view_geometry.h"

namespace vdtm {

ViewCamera ViewCamera::Make(const PinholeIntrinsics& intrinsics, const Rigid3d& cam_from_world,
                            const LocalFrame& frame) {
  ViewCamera view;
  view.intrinsics = intrinsics;
  const glm::dmat3 r = cam_from_world.RotationMatrix();
  // cam = R (local + origin) + t  =>  t_local = R origin + t, computed in double.
  const glm::dvec3 t_local = r * frame.origin + cam_from_world.translation;
  const glm::dvec3 center_local = -(glm::transpose(r) * t_local);
  view.rotation = glm::mat3(r);
  view.translation = glm::vec3(t_local);
  view.center = glm::vec3(center_local);
  const double k[3][3] = {{intrinsics.fx, 0.0, intrinsics.cx},
                          {0.0, intrinsics.fy, intrinsics.cy},
                          {0.0, 0.0, 1.0}};
  for (int row = 0; row < 3; ++row) {
    glm::dvec4 out(0.0);
    for (int j = 0; j < 3; ++j) {
      // glm is column-major: r[col][row].
      out.x += k[row][j] * r[0][j];
      out.y += k[row][j] * r[1][j];
      out.z += k[row][j] * r[2][j];
      out.w += k[row][j] * t_local[j];
    }
    view.projection_rows[row] = glm::vec4(out);
  }
  return view;
}

}  // namespace vdtm
