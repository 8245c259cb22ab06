// Model table and unprojection of COLMAP 3.8's camera models (src/base/camera_models.h).
#include "geometry/camera_models.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"

namespace vdtm {
namespace {

std::vector<CameraModelInfo> MakeModelTable() {
  // Same ids, names, parameter order and index groups as COLMAP 3.8's CAMERA_MODEL_DEFINITIONS.
  // clang-format off
  std::vector<CameraModelInfo> table = {
      {CameraModelId::kSimplePinhole, "SIMPLE_PINHOLE", 3, "f, cx, cy", {0}, {1, 2}, {}},
      {CameraModelId::kPinhole, "PINHOLE", 4, "fx, fy, cx, cy", {0, 1}, {2, 3}, {}},
      {CameraModelId::kSimpleRadial, "SIMPLE_RADIAL", 4, "f, cx, cy, k", {0}, {1, 2}, {3}},
      {CameraModelId::kRadial, "RADIAL", 5, "f, cx, cy, k1, k2", {0}, {1, 2}, {3, 4}},
      {CameraModelId::kOpenCV, "OPENCV", 8, "fx, fy, cx, cy, k1, k2, p1, p2",
       {0, 1}, {2, 3}, {4, 5, 6, 7}},
      {CameraModelId::kOpenCVFisheye, "OPENCV_FISHEYE", 8, "fx, fy, cx, cy, k1, k2, k3, k4",
       {0, 1}, {2, 3}, {4, 5, 6, 7}},
      {CameraModelId::kFullOpenCV, "FULL_OPENCV", 12,
       "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6", {0, 1}, {2, 3},
       {4, 5, 6, 7, 8, 9, 10, 11}},
      {CameraModelId::kFOV, "FOV", 5, "fx, fy, cx, cy, omega", {0, 1}, {2, 3}, {4}},
      {CameraModelId::kSimpleRadialFisheye, "SIMPLE_RADIAL_FISHEYE", 4, "f, cx, cy, k",
       {0}, {1, 2}, {3}},
      {CameraModelId::kRadialFisheye, "RADIAL_FISHEYE", 5, "f, cx, cy, k1, k2",
       {0}, {1, 2}, {3, 4}},
      {CameraModelId::kThinPrismFisheye, "THIN_PRISM_FISHEYE", 12,
       "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1", {0, 1}, {2, 3},
       {4, 5, 6, 7, 8, 9, 10, 11}},
  };
  // clang-format on
  for (size_t i = 0; i < table.size(); ++i) {
    VDTM_CHECK(static_cast<size_t>(table[i].id) == i);
    VDTM_CHECK(table[i].num_params == CameraModelNumParams(table[i].id));
    VDTM_CHECK(table[i].focal_idxs.size() + table[i].pp_idxs.size() + table[i].extra_idxs.size() ==
               static_cast<size_t>(table[i].num_params));
  }
  return table;
}

// Forward-mode dual number with two derivatives: enough to evaluate DistortOnPlaneT and its
// 2x2 Jacobian in one pass without linking Ceres into the geometry library.
struct Dual2 {
  double v = 0.0;
  double d0 = 0.0;
  double d1 = 0.0;
  Dual2() = default;
  explicit Dual2(double value, double der0 = 0.0, double der1 = 0.0)
      : v(value), d0(der0), d1(der1) {}
};

Dual2 operator+(const Dual2& a, const Dual2& b) {
  return Dual2(a.v + b.v, a.d0 + b.d0, a.d1 + b.d1);
}
Dual2 operator-(const Dual2& a, const Dual2& b) {
  return Dual2(a.v - b.v, a.d0 - b.d0, a.d1 - b.d1);
}
Dual2 operator*(const Dual2& a, const Dual2& b) {
  return Dual2(a.v * b.v, a.d0 * b.v + a.v * b.d0, a.d1 * b.v + a.v * b.d1);
}
Dual2 operator/(const Dual2& a, const Dual2& b) {
  const double q = a.v / b.v;
  return Dual2(q, (a.d0 - q * b.d0) / b.v, (a.d1 - q * b.d1) / b.v);
}
bool operator<(const Dual2& a, const Dual2& b) { return a.v < b.v; }
Dual2 sqrt(const Dual2& a) {
  const double s = std::sqrt(a.v);
  return Dual2(s, a.d0 / (2.0 * s), a.d1 / (2.0 * s));
}
Dual2 atan(const Dual2& a) {
  const double g = 1.0 / (1.0 + a.v * a.v);
  return Dual2(std::atan(a.v), a.d0 * g, a.d1 * g);
}
Dual2 tan(const Dual2& a) {
  const double t = std::tan(a.v);
  const double g = 1.0 + t * t;
  return Dual2(t, a.d0 * g, a.d1 * g);
}

constexpr int kMaxParams = 12;
constexpr int kMaxNewtonIterations = 100;
// Normalised-plane residual accepted as converged, relative to the size of the point; the
// iteration itself runs down to rounding error (~1e-16).
constexpr double kResidualTolerance = 1e-13;
// Segment samples for the branch test and steps of the continuation fallback.
constexpr int kBranchSamples = 32;
constexpr int kContinuationSteps = 32;

// Distortion D(p) on the plane, its Jacobian J and the residual F = D(p) - target.
struct PlaneEval {
  double f0, f1;
  double j00, j01, j10, j11;
  bool Finite() const {
    return std::isfinite(f0) && std::isfinite(f1) && std::isfinite(j00) && std::isfinite(j01) &&
           std::isfinite(j10) && std::isfinite(j11);
  }
  double Det() const { return j00 * j11 - j01 * j10; }
};

class PlaneSolver {
 public:
  PlaneSolver(CameraModelId model, const double* params) : model_(model), raw_params_(params) {
    const int n = CameraModelNumParams(model);
    for (int i = 0; i < n; ++i) params_[i] = Dual2(params[i]);
  }

  PlaneEval Evaluate(double a, double b, double target0, double target1) const {
    Dual2 xd, yd;
    DistortOnPlaneT(model_, params_, Dual2(a, 1.0, 0.0), Dual2(b, 0.0, 1.0), &xd, &yd);
    return {xd.v - target0, yd.v - target1, xd.d0, xd.d1, yd.d0, yd.d1};
  }

  // Newton's method for D(p) = target from *p; true if it converged with det J > 0 at the root.
  bool Newton(double target0, double target1, double* a, double* b) const {
    const double scale = std::max({std::abs(target0), std::abs(target1), std::abs(*a), std::abs(*b),
                                   std::numeric_limits<double>::min()});
    double pa = *a;
    double pb = *b;
    for (int iter = 0; iter < kMaxNewtonIterations; ++iter) {
      const PlaneEval e = Evaluate(pa, pb, target0, target1);
      if (!e.Finite()) return false;
      const double det = e.Det();
      if (!(det != 0.0) || !std::isfinite(det)) return false;
      if (e.f0 == 0.0 && e.f1 == 0.0) break;
      const double step0 = (e.j11 * e.f0 - e.j01 * e.f1) / det;
      const double step1 = (e.j00 * e.f1 - e.j10 * e.f0) / det;
      pa -= step0;
      pb -= step1;
      // Stop once the step is at the rounding level of the iterate.
      const double size = std::max(std::abs(pa), std::abs(pb));
      if (std::max(std::abs(step0), std::abs(step1)) <=
          4.0 * std::numeric_limits<double>::epsilon() * size) {
        break;
      }
    }
    const PlaneEval e = Evaluate(pa, pb, target0, target1);
    if (!e.Finite() || !(e.Det() > 0.0)) return false;
    const double residual = std::max(std::abs(e.f0), std::abs(e.f1));
    const double size = std::max(scale, std::max(std::abs(pa), std::abs(pb)));
    if (!(residual <= kResidualTolerance * size)) return false;
    *a = pa;
    *b = pb;
    return true;
  }

  // True if det J > 0 along the segment from the origin (where D is the identity to first order)
  // to p: p then lies on the branch of D through the principal point. Cheap, exact answer first
  // where the distortion is provably unfolded on the disc through p, then sampling.
  bool OnMainBranch(double a, double b) const {
    if (UnfoldedOnDisc(std::hypot(a, b))) return true;
    for (int i = 1; i < kBranchSamples; ++i) {
      const double t = static_cast<double>(i) / kBranchSamples;
      const PlaneEval e = Evaluate(t * a, t * b, 0.0, 0.0);
      if (!e.Finite() || !(e.Det() > 0.0)) return false;
    }
    return true;
  }

  // True if D has det J > 0 and is one-to-one on the whole disc |p| <= rho. For the polynomial
  // models D = identity + E, and a bound L on the spectral norm of E's Jacobian over the disc
  // (sum over terms c s^i of (2i + 1) |c| rho^(2i) for the radial part, 12 (|p1| + |p2|) rho for
  // the tangential part, 2 (|sx1| + |sy1|) rho for the thin prism) proves it when L < 1.
  // FOV's radial map is monotonic for |omega| < pi. FULL_OPENCV's rational factor has no bound.
  bool UnfoldedOnDisc(double rho) const {
    const double* k = raw_params_ + camera_models_internal::ExtraOffset(model_);
    const double r2 = rho * rho;
    const double r4 = r2 * r2;
    double bound = std::numeric_limits<double>::infinity();
    switch (model_) {
      case CameraModelId::kSimplePinhole:
      case CameraModelId::kPinhole:
        return true;
      case CameraModelId::kFOV:
        return std::abs(k[0]) < std::numbers::pi;
      case CameraModelId::kSimpleRadial:
      case CameraModelId::kSimpleRadialFisheye:
        bound = 3 * std::abs(k[0]) * r2;
        break;
      case CameraModelId::kRadial:
      case CameraModelId::kRadialFisheye:
        bound = 3 * std::abs(k[0]) * r2 + 5 * std::abs(k[1]) * r4;
        break;
      case CameraModelId::kOpenCV:
        bound = 3 * std::abs(k[0]) * r2 + 5 * std::abs(k[1]) * r4 +
                12 * (std::abs(k[2]) + std::abs(k[3])) * rho;
        break;
      case CameraModelId::kOpenCVFisheye:
        bound = 3 * std::abs(k[0]) * r2 + 5 * std::abs(k[1]) * r4 + 7 * std::abs(k[2]) * r4 * r2 +
                9 * std::abs(k[3]) * r4 * r4;
        break;
      case CameraModelId::kThinPrismFisheye:
        bound = 3 * std::abs(k[0]) * r2 + 5 * std::abs(k[1]) * r4 + 7 * std::abs(k[4]) * r4 * r2 +
                9 * std::abs(k[5]) * r4 * r4 + 12 * (std::abs(k[2]) + std::abs(k[3])) * rho +
                2 * (std::abs(k[6]) + std::abs(k[7])) * rho;
        break;
      case CameraModelId::kFullOpenCV:
        return false;
    }
    // A margin for rounding in the bound itself.
    return bound < 0.99;
  }

  // Solves D(p) = target on the main branch; *p holds the starting guess.
  bool Solve(double target0, double target1, double* a, double* b) const {
    double pa = *a;
    double pb = *b;
    if (Newton(target0, target1, &pa, &pb) && OnMainBranch(pa, pb)) {
      *a = pa;
      *b = pb;
      return true;
    }
    // Continuation: follow the root from the principal point (p = 0 solves D(p) = 0) along the
    // straight segment to the target, keeping det J > 0 at every step.
    pa = 0.0;
    pb = 0.0;
    for (int i = 1; i <= kContinuationSteps; ++i) {
      const double t = static_cast<double>(i) / kContinuationSteps;
      if (!Newton(t * target0, t * target1, &pa, &pb)) return false;
    }
    // Past a fold Newton can jump to a root of another branch, where det J > 0 again.
    if (!OnMainBranch(pa, pb)) return false;
    *a = pa;
    *b = pb;
    return true;
  }

 private:
  CameraModelId model_;
  const double* raw_params_;
  Dual2 params_[kMaxParams];
};

}  // namespace

const std::vector<CameraModelInfo>& AllCameraModels() {
  static const std::vector<CameraModelInfo> table = MakeModelTable();
  return table;
}

const CameraModelInfo* FindCameraModel(int model_id) {
  const auto& table = AllCameraModels();
  if (model_id < 0 || model_id >= static_cast<int>(table.size())) return nullptr;
  return &table[static_cast<size_t>(model_id)];
}

const CameraModelInfo* FindCameraModel(std::string_view name) {
  for (const CameraModelInfo& info : AllCameraModels()) {
    if (info.name == name) return &info;
  }
  return nullptr;
}

const CameraModelInfo& GetCameraModel(CameraModelId id) {
  const CameraModelInfo* info = FindCameraModel(static_cast<int>(id));
  VDTM_CHECK_MSG(info != nullptr,
                 "unknown camera model id " + std::to_string(static_cast<int>(id)));
  return *info;
}

bool CamFromImageModel(CameraModelId model, const double* params, double x, double y, double* u,
                       double* v) {
  if (!IsKnownCameraModel(model)) return false;
  const bool single = CameraModelHasSingleFocal(model);
  const double fx = params[0];
  const double fy = single ? params[0] : params[1];
  const double cx = single ? params[1] : params[2];
  const double cy = single ? params[2] : params[3];
  if (!(fx != 0.0) || !(fy != 0.0)) return false;
  // Distorted point on the normalised plane.
  const double xd = (x - cx) / fx;
  const double yd = (y - cy) / fy;
  if (!std::isfinite(xd) || !std::isfinite(yd)) return false;

  double pa = xd;
  double pb = yd;
  if (model == CameraModelId::kSimplePinhole || model == CameraModelId::kPinhole) {
    *u = xd;
    *v = yd;
    return true;
  }
  if (model == CameraModelId::kFOV) {
    // Closed-form inverse of the exact model (COLMAP FOVCameraModel::Undistortion): with
    // rd = |(xd, yd)|, r = tan(rd omega) / (2 tan(omega / 2)), i.e. (u, v) = (xd, yd)
    // [tan(y) / y] / [tan(w) / w] with y = rd omega, w = omega / 2. Only rays with
    // rd |omega| < pi/2 are in front. Newton then polishes it to the projection as implemented
    // (which differs inside COLMAP's small-omega band).
    const double omega = params[4];
    const double y2 = (xd * xd + yd * yd) * omega * omega;
    constexpr double kHalfPi = std::numbers::pi / 2.0;
    if (!(y2 < kHalfPi * kHalfPi)) return false;
    const double scale = camera_models_internal::TanOverX(y2) /
                         camera_models_internal::TanOverX(omega * omega / 4.0);
    pa = xd * scale;
    pb = yd * scale;
  }

  const PlaneSolver solver(model, params);
  if (!solver.Solve(xd, yd, &pa, &pb)) return false;

  double ray_u = pa;
  double ray_v = pb;
  if (CameraModelIsFisheye(model)) {
    // Back from the equidistant plane: theta = |(a, b)|, (u, v) = (a, b) tan(theta) / theta.
    const double theta2 = pa * pa + pb * pb;
    constexpr double kHalfPi = std::numbers::pi / 2.0;
    if (!(theta2 < kHalfPi * kHalfPi)) return false;
    const double scale = camera_models_internal::TanOverX(theta2);
    if (!std::isfinite(scale) || !(scale > 0.0)) return false;
    ray_u = pa * scale;
    ray_v = pb * scale;
  }

  // Check by re-projecting: never hand back a ray that does not map to the pixel.
  const double point[3] = {ray_u, ray_v, 1.0};
  double pixel[2];
  if (!ImageFromCamT(model, params, point, pixel)) return false;
  const double tolerance =
      1e-10 * std::max({1.0, std::abs(x), std::abs(y), std::abs(cx), std::abs(cy)});
  if (!(std::abs(pixel[0] - x) <= tolerance) || !(std::abs(pixel[1] - y) <= tolerance)) {
    return false;
  }
  *u = ray_u;
  *v = ray_v;
  return true;
}

}  // namespace vdtm
