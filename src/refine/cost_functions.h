// Ceres cost functors of the refinement (refine.h). Each is a small struct with a templated
// operator() and a static Create(); the parameter layout is written above each one.
//
// Conventions shared by all of them:
//   rotation  4 values (w, x, y, z): the unit quaternion of cam_from_world, the order of COLMAP
//             and of ceres/rotation.h; kept on ceres::QuaternionManifold by the caller.
//   centre    3 values: the camera centre in the refinement frame (world re-centred on the
//             reference camera, see refine.h), so point_in_cam = R (point - centre).
//   camera    the COLMAP model's whole parameter vector (camera_models.h), N = 3..12 values;
//             the caller freezes the entries it does not free with a ceres::SubsetManifold.
// Rotations use ceres::QuaternionRotatePoint, which divides by the norm, so the functors are
// exact off the unit sphere too (numeric differentiation steps leave it).
// Projections go through the exact model (ImageFromCamT, templated for ceres::Jet). A point on
// or behind the camera plane makes the functor return false: Ceres then rejects that step and
// shrinks the trust region; observations behind a camera are dropped before solving, so the
// initial point always evaluates.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/cubic_interpolation.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>

#include <memory>

#include "core/error.h"
#include "geometry/camera_models.h"

namespace vdtm {
namespace refine_internal {

// Calls make.template operator()<N>() with N = the model's parameter count (a compile-time
// constant for ceres::AutoDiffCostFunction).
template <typename Make>
ceres::CostFunction* DispatchNumParams(CameraModelId model, Make&& make) {
  switch (CameraModelNumParams(model)) {
    case 3:
      return make.template operator()<3>();
    case 4:
      return make.template operator()<4>();
    case 5:
      return make.template operator()<5>();
    case 8:
      return make.template operator()<8>();
    case 12:
      return make.template operator()<12>();
  }
  VDTM_CHECK_MSG(false, "camera model without a cost function");
  return nullptr;
}

}  // namespace refine_internal

// Reprojection error of a sparse point in one photo, in pixels (the classic bundle-adjustment
// residual; Triggs et al. 2000, "Bundle Adjustment — A Modern Synthesis"; the layout follows
// Ceres' snavely_reprojection_error.h):
//   residual (2)  projected pixel - observed pixel, divided by `sigma` (pixels)
//   blocks        rotation (4), centre (3), camera (N), point (3, refinement frame)
// The point block is held constant for --fix-points.
struct ReprojectionCost {
  CameraModelId model;
  double observed_x, observed_y;
  double inv_sigma;

  template <typename T>
  bool operator()(const T* rotation, const T* center, const T* camera, const T* point,
                  T* residuals) const {
    const T relative[3] = {point[0] - center[0], point[1] - center[1], point[2] - center[2]};
    T point_in_cam[3];
    ceres::QuaternionRotatePoint(rotation, relative, point_in_cam);
    T pixel[2];
    if (!ImageFromCamT(model, camera, point_in_cam, pixel)) return false;
    residuals[0] = (pixel[0] - observed_x) * inv_sigma;
    residuals[1] = (pixel[1] - observed_y) * inv_sigma;
    return true;
  }

  static ceres::CostFunction* Create(CameraModelId model, double observed_x, double observed_y,
                                     double sigma = 1.0) {
    return refine_internal::DispatchNumParams(model, [&]<int N>() -> ceres::CostFunction* {
      return new ceres::AutoDiffCostFunction<ReprojectionCost, 2, 4, 3, N, 3>(
          new ReprojectionCost{model, observed_x, observed_y, 1.0 / sigma});
    });
  }
};

// One level of a photo's blurred grey pyramid as Ceres reads it: a row-major float grid whose
// sample (row, col) is the pixel centre (col + 0.5, row + 0.5) of that level, and its bicubic
// interpolant (Catmull-Rom, C1, with derivatives for Jets; lookups clamp at the border).
struct PyramidLevelGrid {
  using Grid = ceres::Grid2D<float, 1>;
  using Interpolator = ceres::BiCubicInterpolator<Grid>;
  Grid grid;
  Interpolator interpolator;
  // Level pixels per full-resolution pixel along x and y (1, ~1/2, ~1/4, ...).
  double scale_x, scale_y;

  PyramidLevelGrid(const float* data, int width, int height, double sx, double sy)
      : grid(data, 0, height, 0, width), interpolator(grid), scale_x(sx), scale_y(sy) {}
  // The interpolator refers to `grid`: the object must stay where it was built.
  PyramidLevelGrid(const PyramidLevelGrid&) = delete;
  PyramidLevelGrid& operator=(const PyramidLevelGrid&) = delete;
};

// Photometric consistency of one proxy surface sample seen in one photo (Zhou & Koltun 2014,
// "Color Map Optimization for 3D Reconstruction with Consumer Depth Cameras", eq. 2-3: each
// sample's colour is a free variable and every photo's intensity at the sample's projection must
// match it):
//   residual (1)  (I_level(pixel(sample)) - colour) / sigma, I the photo's blurred grey level
//   blocks        rotation (4), centre (3), camera (N), colour (1)
// The sample (refinement frame) lies on the proxy and is fixed; the projection is the exact
// model at full resolution, scaled into the pyramid level.
struct PhotometricCost {
  CameraModelId model;
  double sample[3];
  const PyramidLevelGrid* level;
  double inv_sigma;

  template <typename T>
  bool operator()(const T* rotation, const T* center, const T* camera, const T* colour,
                  T* residuals) const {
    const T relative[3] = {T(sample[0]) - center[0], T(sample[1]) - center[1],
                           T(sample[2]) - center[2]};
    T point_in_cam[3];
    ceres::QuaternionRotatePoint(rotation, relative, point_in_cam);
    T pixel[2];
    if (!ImageFromCamT(model, camera, point_in_cam, pixel)) return false;
    // Continuous pixel coordinates -> grid indices: the centre of level pixel (i, j) is at
    // (j + 0.5, i + 0.5) in level coordinates.
    const T row = pixel[1] * level->scale_y - 0.5;
    const T col = pixel[0] * level->scale_x - 0.5;
    T intensity;
    level->interpolator.Evaluate(row, col, &intensity);
    residuals[0] = (intensity - colour[0]) * inv_sigma;
    return true;
  }

  static ceres::CostFunction* Create(CameraModelId model, const double* sample,
                                     const PyramidLevelGrid* level, double sigma) {
    return refine_internal::DispatchNumParams(model, [&]<int N>() -> ceres::CostFunction* {
      return new ceres::AutoDiffCostFunction<PhotometricCost, 1, 4, 3, N, 1>(
          new PhotometricCost{model, {sample[0], sample[1], sample[2]}, level, 1.0 / sigma});
    });
  }
};

// Distance of a sparse point to the plane of its nearest proxy face after a similarity moves the
// proxy (point-to-plane ICP; Chen & Medioni 1992, "Object modelling by registration of multiple
// range images"), for --align-mesh:
//   residual (1)  n' . (x - q') / sigma, with q' = e^s R q + t and n' = R n the face's point and
//                 unit normal moved by the similarity, x the sparse point (refinement frame)
//   blocks        rotation (4, w x y z), translation (3), log scale s (1)
struct PointToPlaneCost {
  double point[3];
  double plane_point[3];
  double plane_normal[3];
  double inv_sigma;

  template <typename T>
  bool operator()(const T* rotation, const T* translation, const T* log_scale, T* residuals) const {
    const T q[3] = {T(plane_point[0]), T(plane_point[1]), T(plane_point[2])};
    const T n[3] = {T(plane_normal[0]), T(plane_normal[1]), T(plane_normal[2])};
    T rq[3], rn[3];
    ceres::QuaternionRotatePoint(rotation, q, rq);
    ceres::QuaternionRotatePoint(rotation, n, rn);
    using std::exp;
    const T s = exp(log_scale[0]);
    T distance = T(0);
    for (int i = 0; i < 3; ++i) distance += rn[i] * (T(point[i]) - (s * rq[i] + translation[i]));
    residuals[0] = distance * inv_sigma;
    return true;
  }

  static ceres::CostFunction* Create(const double* point, const double* plane_point,
                                     const double* plane_normal, double sigma) {
    return new ceres::AutoDiffCostFunction<PointToPlaneCost, 1, 4, 3, 1>(
        new PointToPlaneCost{{point[0], point[1], point[2]},
                             {plane_point[0], plane_point[1], plane_point[2]},
                             {plane_normal[0], plane_normal[1], plane_normal[2]},
                             1.0 / sigma});
  }
};

// A sparse point stepped in units of `unit` instead of model units: Plus(x, d) = x + unit d.
// Levenberg-Marquardt damps each tangent direction by its Jacobian column (clamped below at
// Ceres' min_lm_diagonal), so a point 1e12 away, whose column is 1e-12 of a near one's, moved
// by about a trust radius per iteration and the solve ended long before it arrived (the
// stability suite's points at 1e12: 0.331 -> 0.0139 deg, where nearer ones reached 1e-9). With the
// unit at the point's distance from the cameras, every point's column has the size of a near
// one's (f / depth x distance ~ f), whatever its depth.
class ScaledPointManifold : public ceres::Manifold {
 public:
  explicit ScaledPointManifold(double unit) : unit_(unit) { VDTM_CHECK(unit > 0.0); }
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    for (int i = 0; i < 3; ++i) x_plus_delta[i] = x[i] + unit_ * delta[i];
    return true;
  }
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {
    for (int i = 0; i < 9; ++i) jacobian[i] = i % 4 == 0 ? unit_ : 0.0;
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    for (int i = 0; i < 3; ++i) y_minus_x[i] = (y[i] - x[i]) / unit_;
    return true;
  }
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {
    for (int i = 0; i < 9; ++i) jacobian[i] = i % 4 == 0 ? 1.0 / unit_ : 0.0;
    return true;
  }

 private:
  double unit_;
};

}  // namespace vdtm
