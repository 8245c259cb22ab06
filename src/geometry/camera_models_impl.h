// Templated maths of COLMAP 3.8's camera models (src/base/camera_models.h, `WorldToImage` and
// `Distortion` of each model), written so that T may be double or ceres::Jet<double, N>: only
// arithmetic, comparisons and unqualified sqrt/atan/tan calls (found by ADL for Jets).
//
// Every model maps a point in the camera frame (x right, y down, z forward) in three steps:
//   1. normalise:         (u, v) = (x / z, y / z), only for z > 0 (cheirality);
//   2. distort:           (xd, yd) = D(u, v), the model's distortion on the normalised plane;
//   3. to pixels:         pixel = (fx xd + cx, fy yd + cy); upper-left pixel centre is (0.5, 0.5).
// The fisheye models (OPENCV_FISHEYE, SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE, THIN_PRISM_FISHEYE)
// first go to the equidistant plane (a, b) = (theta / r) (u, v) with r = |(u, v)|,
// theta = atan(r), and then apply a polynomial in (a, b); COLMAP writes the same maps as
// u * theta_d / r. We call the plane the polynomial acts on the "distortion plane": (u, v) for the
// perspective models, (a, b) for the fisheye models.
//
// Small-argument limits. Fisheye: COLMAP switches to the identity when r < DBL_EPSILON; here
// theta / r = atan(r) / r switches to its Taylor series below r^2 = 1e-4 (exact to double
// precision, truncation error < 2e-17), so the map is the same to rounding, has no division by
// zero and keeps finite Jet derivatives at r = 0. FOV: for omega^2 < 1e-4 COLMAP uses the series
// 1 - omega^2/12 + omega^2 r^2/3, and we keep it verbatim so that projections match the model
// COLMAP fitted (note: that is the series of the *inverse* factor; the exact factor is
// 1 + omega^2/12 - omega^2 r^2/3, so inside this band COLMAP's model differs from Devernay &
// Faugeras' by omega^2 (2 r^2/3 - 1/6) relative, < 5e-5). For r^2 < 1e-4 COLMAP switches to a
// second-order series in r that jumps at the switch by up to ~(2 r tan(omega/2))^4 / 5 relative
// (~2e-9 for omega = 0.9, ~3e-6 for omega = 2.5); a jump would leave a ring of pixels without a
// ray, so there we use the exact formula with series for atan(x)/x and tan(x)/x that are exact to
// double precision. Everywhere else the formulas are COLMAP's term for term.
#pragma once

#include <cmath>

#include "geometry/camera_models.h"

namespace vdtm {

inline constexpr int kNumCameraModels = 11;  // ids 0..10 as in COLMAP 3.8

// Number of parameters of a model, usable at compile time; -1 for ids COLMAP 3.8 does not define.
constexpr int CameraModelNumParams(CameraModelId model) {
  switch (model) {
    case CameraModelId::kSimplePinhole:
      return 3;
    case CameraModelId::kPinhole:
      return 4;
    case CameraModelId::kSimpleRadial:
      return 4;
    case CameraModelId::kRadial:
      return 5;
    case CameraModelId::kOpenCV:
      return 8;
    case CameraModelId::kOpenCVFisheye:
      return 8;
    case CameraModelId::kFullOpenCV:
      return 12;
    case CameraModelId::kFOV:
      return 5;
    case CameraModelId::kSimpleRadialFisheye:
      return 4;
    case CameraModelId::kRadialFisheye:
      return 5;
    case CameraModelId::kThinPrismFisheye:
      return 12;
  }
  return -1;
}

// True for the models with one focal length f at params[0] and (cx, cy) at params[1..2]; the
// others have fx, fy, cx, cy at params[0..3].
constexpr bool CameraModelHasSingleFocal(CameraModelId model) {
  return model == CameraModelId::kSimplePinhole || model == CameraModelId::kSimpleRadial ||
         model == CameraModelId::kRadial || model == CameraModelId::kSimpleRadialFisheye ||
         model == CameraModelId::kRadialFisheye;
}

// True where the distortion polynomial acts on the equidistant plane (a, b) = atan(r)/r (u, v).
constexpr bool CameraModelIsFisheye(CameraModelId model) {
  return model == CameraModelId::kOpenCVFisheye || model == CameraModelId::kSimpleRadialFisheye ||
         model == CameraModelId::kRadialFisheye || model == CameraModelId::kThinPrismFisheye;
}

constexpr bool IsKnownCameraModel(CameraModelId model) { return CameraModelNumParams(model) > 0; }

namespace camera_models_internal {

// Below this squared argument the Taylor series of atan(x)/x and tan(x)/x are used; their first
// omitted terms, x^8/9 and 62 x^8/2835, are then below 1.2e-17.
inline constexpr double kSeriesSwitchSquared = 1e-4;

// atan(x) / x as a function of x^2 (the function is even, so no square root is needed near 0).
template <typename T>
T AtanOverX(const T& x2) {
  using std::atan;
  using std::sqrt;
  if (x2 < T(kSeriesSwitchSquared)) {
    // 1 - x^2/3 + x^4/5 - x^6/7
    return T(1) - x2 * (T(1.0 / 3.0) - x2 * (T(1.0 / 5.0) - x2 * T(1.0 / 7.0)));
  }
  const T x = sqrt(x2);
  return atan(x) / x;
}

// tan(x) / x as a function of x^2.
template <typename T>
T TanOverX(const T& x2) {
  using std::sqrt;
  using std::tan;
  if (x2 < T(kSeriesSwitchSquared)) {
    // 1 + x^2/3 + 2 x^4/15 + 17 x^6/315
    return T(1) + x2 * (T(1.0 / 3.0) + x2 * (T(2.0 / 15.0) + x2 * T(17.0 / 315.0)));
  }
  const T x = sqrt(x2);
  return tan(x) / x;
}

// Index of the first distortion parameter.
constexpr int ExtraOffset(CameraModelId model) { return CameraModelHasSingleFocal(model) ? 3 : 4; }

}  // namespace camera_models_internal

// The model's map on its distortion plane (see the file comment): (a, b) -> (xd, yd), where
// (a, b) = (u, v) for perspective models and the equidistant point for fisheye models. params is
// the model's whole parameter vector. Returns false for unknown models.
template <typename T>
bool DistortOnPlaneT(CameraModelId model, const T* params, const T& a, const T& b, T* xd, T* yd) {
  using std::tan;
  namespace internal = camera_models_internal;
  const T* k = params + internal::ExtraOffset(model);
  const T a2 = a * a;
  const T ab = a * b;
  const T b2 = b * b;
  const T r2 = a2 + b2;
  switch (model) {
    case CameraModelId::kSimplePinhole:
    case CameraModelId::kPinhole:
      *xd = a;
      *yd = b;
      return true;
    case CameraModelId::kSimpleRadial: {
      // COLMAP SimpleRadialCameraModel::Distortion: du = u k r^2.
      const T radial = k[0] * r2;
      *xd = a + a * radial;
      *yd = b + b * radial;
      return true;
    }
    case CameraModelId::kRadial: {
      // COLMAP RadialCameraModel::Distortion: du = u (k1 r^2 + k2 r^4).
      const T radial = k[0] * r2 + k[1] * r2 * r2;
      *xd = a + a * radial;
      *yd = b + b * radial;
      return true;
    }
    case CameraModelId::kOpenCV: {
      // COLMAP OpenCVCameraModel::Distortion (k1, k2, p1, p2).
      const T radial = k[0] * r2 + k[1] * r2 * r2;
      *xd = a + (a * radial + T(2) * k[2] * ab + k[3] * (r2 + T(2) * a2));
      *yd = b + (b * radial + T(2) * k[3] * ab + k[2] * (r2 + T(2) * b2));
      return true;
    }
    case CameraModelId::kFullOpenCV: {
      // COLMAP FullOpenCVCameraModel::Distortion (k1, k2, p1, p2, k3, k4, k5, k6): rational
      // radial factor (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6).
      const T r4 = r2 * r2;
      const T r6 = r4 * r2;
      const T radial =
          (T(1) + k[0] * r2 + k[1] * r4 + k[4] * r6) / (T(1) + k[5] * r2 + k[6] * r4 + k[7] * r6);
      *xd = a * radial + T(2) * k[2] * ab + k[3] * (r2 + T(2) * a2);
      *yd = b * radial + T(2) * k[3] * ab + k[2] * (r2 + T(2) * b2);
      return true;
    }
    case CameraModelId::kFOV: {
      // COLMAP FOVCameraModel::Distortion (Devernay & Faugeras 2001, "Straight lines have to be
      // straight"): (xd, yd) = (u, v) atan(2 r tan(omega / 2)) / (r omega), written as
      // [atan(x) / x] [tan(omega / 2) / (omega / 2)] with x = 2 r tan(omega / 2), which has the
      // r -> 0 limit built in.
      const T omega = k[0];
      const T omega2 = omega * omega;
      T factor;
      if (omega2 < T(1e-4)) {
        // COLMAP 3.8's small-omega branch, verbatim (see the file comment).
        factor = (omega2 * r2) / T(3) - omega2 / T(12) + T(1);
      } else {
        const T tan_half_omega = tan(omega / T(2));
        const T x2 = T(4) * r2 * tan_half_omega * tan_half_omega;
        factor = internal::AtanOverX(x2) * internal::TanOverX(omega2 / T(4));
      }
      *xd = a * factor;
      *yd = b * factor;
      return true;
    }
    case CameraModelId::kOpenCVFisheye: {
      // COLMAP OpenCVFisheyeCameraModel::Distortion: theta_d = theta (1 + k1 theta^2 + k2 theta^4
      // + k3 theta^6 + k4 theta^8); on the equidistant plane theta^2 = a^2 + b^2.
      const T t2 = r2;
      const T t4 = t2 * t2;
      const T poly = T(1) + k[0] * t2 + k[1] * t4 + k[2] * t4 * t2 + k[3] * t4 * t4;
      *xd = a * poly;
      *yd = b * poly;
      return true;
    }
    case CameraModelId::kSimpleRadialFisheye: {
      // COLMAP SimpleRadialFisheyeCameraModel::Distortion: theta_d = theta (1 + k theta^2).
      const T poly = T(1) + k[0] * r2;
      *xd = a * poly;
      *yd = b * poly;
      return true;
    }
    case CameraModelId::kRadialFisheye: {
      // COLMAP RadialFisheyeCameraModel::Distortion: theta_d = theta (1 + k1 theta^2 +
      // k2 theta^4).
      const T poly = T(1) + k[0] * r2 + k[1] * r2 * r2;
      *xd = a * poly;
      *yd = b * poly;
      return true;
    }
    case CameraModelId::kThinPrismFisheye: {
      // COLMAP ThinPrismFisheyeCameraModel::Distortion (k1, k2, p1, p2, k3, k4, sx1, sy1),
      // applied to the equidistant point as in its WorldToImage.
      const T r4 = r2 * r2;
      const T r6 = r4 * r2;
      const T r8 = r4 * r4;
      const T radial = k[0] * r2 + k[1] * r4 + k[4] * r6 + k[5] * r8;
      *xd = a + (a * radial + T(2) * k[2] * ab + k[3] * (r2 + T(2) * a2) + k[6] * r2);
      *yd = b + (b * radial + T(2) * k[3] * ab + k[2] * (r2 + T(2) * b2) + k[7] * r2);
      return true;
    }
  }
  return false;
}

// Pixel of a point in the camera frame (x, y, z), with the model's distortion; the same maths as
// COLMAP 3.8's `CameraModelWorldToImage`. params holds CameraModelNumParams(model) values in
// COLMAP's order. Returns false, leaving pixel untouched, when z <= 0 (the point is behind or on
// the camera plane; also for NaN z) or the model id is unknown.
template <typename T>
bool ImageFromCamT(CameraModelId model, const T* params, const T* point_in_cam, T* pixel) {
  if (!IsKnownCameraModel(model)) return false;
  if (!(point_in_cam[2] > T(0))) return false;
  const T u = point_in_cam[0] / point_in_cam[2];
  const T v = point_in_cam[1] / point_in_cam[2];
  T a = u;
  T b = v;
  if (CameraModelIsFisheye(model)) {
    const T theta_over_r = camera_models_internal::AtanOverX(u * u + v * v);
    a = u * theta_over_r;
    b = v * theta_over_r;
  }
  T xd, yd;
  if (!DistortOnPlaneT(model, params, a, b, &xd, &yd)) return false;
  if (CameraModelHasSingleFocal(model)) {
    pixel[0] = params[0] * xd + params[1];
    pixel[1] = params[0] * yd + params[2];
  } else {
    pixel[0] = params[0] * xd + params[2];
    pixel[1] = params[1] * yd + params[3];
  }
  return true;
}

// Normalised coordinates (u, v) of the viewing ray (u, v, 1) through pixel (x, y): the inverse of
// ImageFromCamT for z = 1. The distortion is inverted by Newton's method with an analytic
// Jacobian on the model's distortion plane (COLMAP's IterativeUndistortion uses central
// differences; the root is the same), starting from the undistorted guess and, if that fails,
// by continuation from the principal point. FOV starts from its closed-form inverse.
// The result is accepted only if (1) it re-projects to (x, y) within 1e-10 relative, (2) it lies
// on the branch of the distortion through the principal point, not beyond a fold of a strong
// radial distortion: the Jacobian determinant is positive at it and, unless a bound on the
// distortion's Jacobian proves the whole disc through it unfolded (the usual case), at 31 evenly
// spaced points of the segment from the principal point to it (folds narrower than that sampling
// could slip through), and (3) for fisheye and FOV models the ray is less than 90 degrees off
// axis. Otherwise returns false and leaves u, v untouched: pixels outside the model's valid image
// region fail loudly instead of giving a wrong ray. About 0.2 us per call for mild distortion.
bool CamFromImageModel(CameraModelId model, const double* params, double x, double y, double* u,
                       double* v);

}  // namespace vdtm
