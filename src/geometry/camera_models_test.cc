// Tests of COLMAP 3.8's camera models: the model table, projections against values worked out by
// hand and against an independent transcription of COLMAP's formulas, round trips, cheirality,
// malformed parameters, strong distortion and extreme intrinsics.
#include "geometry/camera_models.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "testing/cameras.h"

namespace vdtm {
namespace {

using M = CameraModelId;

constexpr double kPi = std::numbers::pi;

using testing::MakeCamera;
using testing::ModerateCameras;

std::string Name(const Camera& camera) { return std::string(GetCameraModel(camera.model).name); }

// Independent, literal transcription of COLMAP 3.8's WorldToImage for each model, for
// comparison only (FOV: COLMAP's omega^2 < 1e-4 series, elsewhere the exact formula rather than
// COLMAP's r^2 < 1e-4 series).
glm::dvec2 ReferenceProject(const Camera& camera, const glm::dvec3& p) {
  const std::vector<double>& q = camera.params;
  const double u = p.x / p.z;
  const double v = p.y / p.z;
  const double r2 = u * u + v * v;
  const double r = std::sqrt(r2);
  double xd = u;
  double yd = v;
  double fx, fy, cx, cy;
  const double* k;
  if (CameraModelHasSingleFocal(camera.model)) {
    fx = fy = q[0];
    cx = q[1];
    cy = q[2];
    k = q.data() + 3;
  } else {
    fx = q[0];
    fy = q[1];
    cx = q[2];
    cy = q[3];
    k = q.data() + 4;
  }
  const double theta = std::atan(r);
  switch (camera.model) {
    case M::kSimplePinhole:
    case M::kPinhole:
      break;
    case M::kSimpleRadial:
      xd = u + u * k[0] * r2;
      yd = v + v * k[0] * r2;
      break;
    case M::kRadial:
      xd = u + u * (k[0] * r2 + k[1] * r2 * r2);
      yd = v + v * (k[0] * r2 + k[1] * r2 * r2);
      break;
    case M::kOpenCV: {
      const double radial = k[0] * r2 + k[1] * r2 * r2;
      xd = u + u * radial + 2 * k[2] * u * v + k[3] * (r2 + 2 * u * u);
      yd = v + v * radial + 2 * k[3] * u * v + k[2] * (r2 + 2 * v * v);
      break;
    }
    case M::kFullOpenCV: {
      const double radial = (1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2) /
                            (1 + k[5] * r2 + k[6] * r2 * r2 + k[7] * r2 * r2 * r2);
      xd = u * radial + 2 * k[2] * u * v + k[3] * (r2 + 2 * u * u);
      yd = v * radial + 2 * k[3] * u * v + k[2] * (r2 + 2 * v * v);
      break;
    }
    case M::kFOV: {
      const double w = k[0];
      double factor = 1.0;
      if (w * w < 1e-4) {
        factor = w * w * r2 / 3 - w * w / 12 + 1;
      } else if (r > 0) {
        factor = std::atan(2 * r * std::tan(w / 2)) / (r * w);
      } else {
        factor = 2 * std::tan(w / 2) / w;
      }
      xd = u * factor;
      yd = v * factor;
      break;
    }
    case M::kOpenCVFisheye:
    case M::kSimpleRadialFisheye:
    case M::kRadialFisheye: {
      const double t2 = theta * theta;
      double poly = 1 + k[0] * t2;
      if (camera.model == M::kRadialFisheye) poly += k[1] * t2 * t2;
      if (camera.model == M::kOpenCVFisheye) {
        poly += k[1] * t2 * t2 + k[2] * t2 * t2 * t2 + k[3] * t2 * t2 * t2 * t2;
      }
      if (r > 1e-300) {
        xd = u * theta * poly / r;
        yd = v * theta * poly / r;
      }
      break;
    }
    case M::kThinPrismFisheye: {
      const double a = r > 1e-300 ? theta * u / r : u;
      const double b = r > 1e-300 ? theta * v / r : v;
      const double t2 = a * a + b * b;
      const double radial =
          k[0] * t2 + k[1] * t2 * t2 + k[4] * t2 * t2 * t2 + k[5] * t2 * t2 * t2 * t2;
      xd = a + a * radial + 2 * k[2] * a * b + k[3] * (t2 + 2 * a * a) + k[6] * t2;
      yd = b + b * radial + 2 * k[3] * a * b + k[2] * (t2 + 2 * b * b) + k[7] * t2;
      break;
    }
  }
  return {fx * xd + cx, fy * yd + cy};
}

void ExpectPixel(const Camera& camera, const glm::dvec3& point, double x, double y, double tol) {
  const auto pixel = camera.ImageFromCam(point);
  ASSERT_TRUE(pixel.has_value()) << Name(camera);
  EXPECT_NEAR(pixel->x, x, tol) << Name(camera);
  EXPECT_NEAR(pixel->y, y, tol) << Name(camera);
}

// Every pixel of a (n+1) x (n+1) grid over [0, width] x [0, height], borders included.
std::vector<glm::dvec2> PixelGrid(const Camera& camera, int n = 24) {
  std::vector<glm::dvec2> grid;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      grid.emplace_back(static_cast<double>(camera.width) * i / n,
                        static_cast<double>(camera.height) * j / n);
    }
  }
  return grid;
}

// Unprojects and re-projects `pixel`; returns false if unprojection failed, and checks the round
// trip otherwise.
bool RoundTrip(const Camera& camera, const glm::dvec2& pixel, double tol = 1e-9) {
  const auto ray = camera.CamFromImage(pixel);
  if (!ray.has_value()) return false;
  EXPECT_EQ(ray->z, 1.0);
  const auto back = camera.ImageFromCam(*ray);
  EXPECT_TRUE(back.has_value()) << Name(camera);
  if (!back.has_value()) return true;
  EXPECT_NEAR(back->x, pixel.x, tol) << Name(camera) << " at " << pixel.x << ", " << pixel.y;
  EXPECT_NEAR(back->y, pixel.y, tol) << Name(camera) << " at " << pixel.x << ", " << pixel.y;
  return true;
}

TEST(CameraModelTable, IdsNamesAndCountsMatchColmap38) {
  const std::vector<std::pair<std::string, int>> expected = {{"SIMPLE_PINHOLE", 3},
                                                             {"PINHOLE", 4},
                                                             {"SIMPLE_RADIAL", 4},
                                                             {"RADIAL", 5},
                                                             {"OPENCV", 8},
                                                             {"OPENCV_FISHEYE", 8},
                                                             {"FULL_OPENCV", 12},
                                                             {"FOV", 5},
                                                             {"SIMPLE_RADIAL_FISHEYE", 4},
                                                             {"RADIAL_FISHEYE", 5},
                                                             {"THIN_PRISM_FISHEYE", 12}};
  ASSERT_EQ(AllCameraModels().size(), expected.size());
  for (int id = 0; id < static_cast<int>(expected.size()); ++id) {
    const CameraModelInfo* by_id = FindCameraModel(id);
    ASSERT_NE(by_id, nullptr);
    EXPECT_EQ(static_cast<int>(by_id->id), id);
    EXPECT_EQ(by_id->name, expected[id].first);
    EXPECT_EQ(by_id->num_params, expected[id].second);
    EXPECT_EQ(CameraModelNumParams(by_id->id), expected[id].second);
    EXPECT_EQ(FindCameraModel(expected[id].first), by_id);
    EXPECT_EQ(&GetCameraModel(static_cast<CameraModelId>(id)), by_id);
    EXPECT_EQ(by_id->focal_idxs.size() + by_id->pp_idxs.size() + by_id->extra_idxs.size(),
              static_cast<size_t>(by_id->num_params));
  }
  EXPECT_EQ(FindCameraModel("OPENCV")->params_info, "fx, fy, cx, cy, k1, k2, p1, p2");
  EXPECT_EQ(FindCameraModel("THIN_PRISM_FISHEYE")->params_info,
            "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1");
  EXPECT_EQ(FindCameraModel("RADIAL")->pp_idxs, (std::vector<int>{1, 2}));
  EXPECT_EQ(FindCameraModel("FOV")->extra_idxs, (std::vector<int>{4}));
  static_assert(CameraModelNumParams(CameraModelId::kFullOpenCV) == 12);
}

TEST(CameraModelTable, UnknownIdsAndNamesAreNull) {
  // 11+ are models added after COLMAP 3.8 (e.g. RAD_TAN_THIN_PRISM_FISHEYE in 3.11).
  for (int id : {-1, 11, 12, 13, 100, 1 << 30}) EXPECT_EQ(FindCameraModel(id), nullptr) << id;
  for (const char* name : {"", "pinhole", "Pinhole", "PINHOLE ", " PINHOLE", "SIMPLE",
                           "RAD_TAN_THIN_PRISM_FISHEYE", "SIMPLE_DIVISION"}) {
    EXPECT_EQ(FindCameraModel(std::string_view(name)), nullptr) << name;
  }
  EXPECT_FALSE(IsKnownCameraModel(static_cast<CameraModelId>(11)));
  EXPECT_EQ(CameraModelNumParams(static_cast<CameraModelId>(11)), -1);
}

// Point (0.3, -0.2, 2): u = 0.15, v = -0.1, r^2 = 0.0325, r = 0.18027756377319946.
TEST(CameraModels, ProjectionMatchesHandWorkedValues) {
  const glm::dvec3 p(0.3, -0.2, 2.0);
  // x = 500 * 0.15 + 320 = 395, y = 500 * -0.1 + 240 = 190.
  ExpectPixel(MakeCamera(M::kSimplePinhole, {500, 320, 240}), p, 395.0, 190.0, 1e-12);
  // y = 450 * -0.1 + 240 = 195.
  ExpectPixel(MakeCamera(M::kPinhole, {500, 450, 320, 240}), p, 395.0, 195.0, 1e-12);
  // k r^2 = 0.00325; xd = 0.15 * 1.00325 = 0.1504875 -> 395.24375; yd = -0.100325 -> 189.8375.
  ExpectPixel(MakeCamera(M::kSimpleRadial, {500, 320, 240, 0.1}), p, 395.24375, 189.8375, 1e-10);
  // radial = 0.1 * 0.0325 - 0.05 * 0.0325^2 = 0.0031971875;
  // xd = 0.15 * 1.0031971875 = 0.150479578125 -> 395.2397890625; yd -> 189.840140625.
  ExpectPixel(MakeCamera(M::kRadial, {500, 320, 240, 0.1, -0.05}), p, 395.2397890625, 189.840140625,
              1e-10);
  // radial as above; du = 0.15 radial + 2 p1 uv + p2 (r^2 + 2u^2)
  //   = 0.000479578125 - 0.00003 - 0.002 * 0.0775 = 0.000294578125 -> x = 395.1472890625;
  // dv = -0.1 radial + 2 p2 uv + p1 (r^2 + 2v^2)
  //   = -0.00031971875 + 0.00006 + 0.001 * 0.0525 = -0.00020721875 -> y = 194.9067515625.
  ExpectPixel(MakeCamera(M::kOpenCV, {500, 450, 320, 240, 0.1, -0.05, 0.001, -0.002}), p,
              395.1472890625, 194.9067515625, 1e-10);
  // theta = atan(r) = 0.17836177815261596; theta_d = theta (1 + 0.05 t^2 - 0.01 t^4
  // + 0.002 t^6 - 0.0005 t^8) = 0.17864369489837289; xd = u theta_d / r = 0.14864053892179111
  // -> x = 300 xd + 320; yd = -0.099093692614527405 -> y = 310 yd + 240.
  const Camera opencv_fisheye =
      MakeCamera(M::kOpenCVFisheye, {300, 310, 320, 240, 0.05, -0.01, 0.002, -0.0005});
  ExpectPixel(opencv_fisheye, p, 364.59216167653733, 209.2809552894965, 1e-9);
  // 80 degrees off axis: u = tan(80 deg) = 5.6712818196177, theta = 1.3962634015954634,
  // theta_d = 1.4899062218575626 -> x = 300 * 1.4899062218575626 + 320.
  ExpectPixel(opencv_fisheye, glm::dvec3(5.6712818196177, 0.0, 1.0), 766.97186655726878, 240.0,
              1e-9);
  // radial = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6) = 1.0025562866163391;
  // xd = 0.15 radial + 2 p1 uv + p2 (r^2 + 2u^2) = 0.15019844299245087,
  // yd = -0.1 radial + 2 p2 uv + p1 (r^2 + 2v^2) = -0.10014312866163391.
  ExpectPixel(MakeCamera(M::kFullOpenCV,
                         {500, 450, 320, 240, 0.1, -0.05, 0.001, -0.002, 0.01, 0.02, -0.01, 0.005}),
              p, 395.09922149622543, 194.93559210226474, 1e-9);
  // factor = atan(2 r tan(0.45)) / (0.9 r) = 1.0627948319664873; xd = 0.15941922479497309,
  // yd = -0.10627948319664873.
  ExpectPixel(MakeCamera(M::kFOV, {400, 410, 320, 240, 0.9}), p, 383.76768991798924,
              196.42541188937402, 1e-9);
  // theta_d = theta (1 + 0.05 theta^2) = 0.17864548863641924.
  ExpectPixel(MakeCamera(M::kSimpleRadialFisheye, {300, 320, 240, 0.05}), p, 364.59260942061816,
              210.27159371958789, 1e-9);
  // theta_d = theta (1 + 0.05 theta^2 - 0.01 theta^4) = 0.17864368350441274.
  ExpectPixel(MakeCamera(M::kRadialFisheye, {300, 320, 240, 0.05, -0.01}), p, 364.59215883243296,
              210.27189411171136, 1e-9);
  // (a, b) = theta (u, v) / r = (0.14840597001050528, -0.098937313340336856), then the OpenCV
  // polynomial with k3 t^6 + k4 t^8 and thin prism sx1 t^2, sy1 t^2 on (a, b):
  // xd = 0.14848171901706157, yd = -0.098993114832025339.
  ExpectPixel(MakeCamera(M::kThinPrismFisheye, {300, 310, 320, 240, 0.05, -0.01, 0.001, -0.002,
                                                0.002, -0.0005, 0.0007, -0.0003}),
              p, 364.54451570511847, 209.31213440207214, 1e-9);
}

TEST(CameraModels, ProjectionMatchesIndependentTranscription) {
  std::mt19937 rng(20240601);
  std::uniform_real_distribution<double> lateral(-1.5, 1.5);
  std::uniform_real_distribution<double> depth(0.5, 10.0);
  for (const Camera& camera : ModerateCameras()) {
    for (int i = 0; i < 500; ++i) {
      const double z = depth(rng);
      const glm::dvec3 p(lateral(rng) * z, lateral(rng) * z, z);
      const glm::dvec2 expected = ReferenceProject(camera, p);
      ExpectPixel(camera, p, expected.x, expected.y, 1e-12 * (1.0 + glm::length(expected)));
    }
  }
}

TEST(CameraModels, SmallRadiusLimitIsContinuousAndExact) {
  // On the axis every model maps to the principal point; near it, and on both sides of the
  // series switch at r^2 = 1e-4, the projection agrees with the exact formula.
  for (const Camera& camera : ModerateCameras()) {
    const double cx = camera.PrincipalPointX();
    const double cy = camera.PrincipalPointY();
    ExpectPixel(camera, glm::dvec3(0.0, 0.0, 1.0), cx, cy, 0.0);
    for (const double r :
         {1e-300, 1e-12, 1e-6, 0.01 * (1 - 1e-12), 0.01, 0.01 * (1 + 1e-12), 0.02}) {
      const glm::dvec3 p(0.6 * r, -0.8 * r, 1.0);
      const glm::dvec2 expected = ReferenceProject(camera, p);
      ExpectPixel(camera, p, expected.x, expected.y, 1e-12);
    }
  }
}

TEST(CameraModels, FovLimitsOmegaToZero) {
  // omega = 0 is the pinhole; for omega^2 < 1e-4 COLMAP's series 1 - omega^2/12 + omega^2 r^2/3.
  const Camera pinhole = MakeCamera(M::kPinhole, {400, 410, 320, 240});
  const glm::dvec3 p(0.3, -0.2, 1.0);
  const glm::dvec2 expected = *pinhole.ImageFromCam(p);
  ExpectPixel(MakeCamera(M::kFOV, {400, 410, 320, 240, 0.0}), p, expected.x, expected.y, 1e-12);
  // omega = 0.005, r^2 = 0.13: factor = 1 + 2.5e-5 (0.13/3 - 1/12) = 1 - 2.5e-5 * 0.04
  // = 0.999999; x = 120 * 0.999999 + 320 = 439.99988, y = -82 * 0.999999 + 240 = 158.000082.
  ExpectPixel(MakeCamera(M::kFOV, {400, 410, 320, 240, 0.005}), p, 439.99988, 158.000082, 1e-9);
  for (const double omega : {1e-9, 1e-4, 5e-3, 0.0099, 0.0101, 0.5, 2.0}) {
    const Camera fov = MakeCamera(M::kFOV, {400, 410, 320, 240, omega});
    const glm::dvec2 ref = ReferenceProject(fov, p);
    ExpectPixel(fov, p, ref.x, ref.y, 1e-10);
    EXPECT_TRUE(RoundTrip(fov, ref));
  }
}

TEST(CameraModels, FovSmallRadiusMatchesColmapSeriesToItsTruncationError) {
  // COLMAP's r^2 < 1e-4 series -2 t (4 r^2 t^2 - 3) / (3 omega), t = tan(omega / 2), against the
  // exact model used here: they differ by about (2 r t)^4 / 5 relative.
  for (const double omega : {0.9, 2.5}) {
    const double t = std::tan(omega / 2);
    for (const double r : {1e-6, 1e-3, 0.00999}) {
      const double params[5] = {400, 400, 320, 240, omega};
      const double colmap_factor = -2 * t * (4 * r * r * t * t - 3) / (3 * omega);
      double xd = 0.0;
      double yd = 0.0;
      ASSERT_TRUE(DistortOnPlaneT(M::kFOV, params, r, 0.0, &xd, &yd));
      const double factor = xd / r;
      const double x4 = std::pow(2 * r * t, 4);
      EXPECT_NEAR(factor, colmap_factor, 0.25 * x4 * colmap_factor + 1e-14) << omega << " " << r;
      EXPECT_GT(std::abs(factor - colmap_factor), 0.15 * x4 * colmap_factor - 1e-14);
    }
  }
}

TEST(CameraModels, PointToPixelToRayKeepsDirection) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> lateral(-0.8, 0.8);
  for (const Camera& camera : ModerateCameras()) {
    for (int i = 0; i < 300; ++i) {
      const glm::dvec3 p(lateral(rng) * 3.0, lateral(rng) * 3.0, 3.0);
      const auto pixel = camera.ImageFromCam(p);
      ASSERT_TRUE(pixel.has_value());
      const auto ray = camera.CamFromImage(*pixel);
      ASSERT_TRUE(ray.has_value()) << Name(camera);
      EXPECT_NEAR(ray->x, p.x / p.z, 1e-10) << Name(camera);
      EXPECT_NEAR(ray->y, p.y / p.z, 1e-10) << Name(camera);
    }
  }
}

TEST(CameraModels, PointsBehindOrOnCameraPlaneDoNotProject) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Camera& camera : ModerateCameras()) {
    for (const glm::dvec3& p :
         {glm::dvec3(0.1, 0.2, 0.0), glm::dvec3(0.1, 0.2, -0.0), glm::dvec3(0.0, 0.0, -1.0),
          glm::dvec3(0.1, 0.2, -1e-300), glm::dvec3(5.0, -3.0, -2.0), glm::dvec3(0.0, 0.0, nan)}) {
      EXPECT_FALSE(camera.ImageFromCam(p).has_value()) << Name(camera) << " z = " << p.z;
    }
    EXPECT_TRUE(camera.ImageFromCam(glm::dvec3(0.1, 0.2, 1e-3)).has_value()) << Name(camera);
  }
}

TEST(CameraModels, WrongParameterCountIsRejected) {
  for (const Camera& good : ModerateCameras()) {
    for (const int delta : {-1, 1}) {
      Camera bad = good;
      if (delta < 0) bad.params.pop_back();
      if (delta > 0) bad.params.push_back(0.0);
      EXPECT_FALSE(bad.ImageFromCam(glm::dvec3(0.1, 0.2, 1.0)).has_value()) << Name(good);
      EXPECT_FALSE(bad.CamFromImage(glm::dvec2(100.0, 100.0)).has_value()) << Name(good);
    }
    Camera empty = good;
    empty.params.clear();
    EXPECT_FALSE(empty.ImageFromCam(glm::dvec3(0.1, 0.2, 1.0)).has_value());
    EXPECT_FALSE(empty.CamFromImage(glm::dvec2(100.0, 100.0)).has_value());
  }
  // A model id from a newer COLMAP, even with a plausible parameter vector.
  Camera unknown = MakeCamera(static_cast<CameraModelId>(11), std::vector<double>(12, 1.0));
  EXPECT_FALSE(unknown.ImageFromCam(glm::dvec3(0.1, 0.2, 1.0)).has_value());
  EXPECT_FALSE(unknown.CamFromImage(glm::dvec2(100.0, 100.0)).has_value());
}

TEST(CameraModels, NonFiniteInputsFailLoudly) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Camera& camera : ModerateCameras()) {
    EXPECT_FALSE(camera.CamFromImage(glm::dvec2(nan, 10.0)).has_value()) << Name(camera);
    EXPECT_FALSE(camera.CamFromImage(glm::dvec2(10.0, inf)).has_value()) << Name(camera);
    EXPECT_FALSE(camera.ImageFromCam(glm::dvec3(inf, 0.0, 1.0)).has_value()) << Name(camera);
    Camera zero_focal = camera;
    zero_focal.params[0] = 0.0;
    EXPECT_FALSE(zero_focal.CamFromImage(glm::dvec2(10.0, 10.0)).has_value()) << Name(camera);
  }
}

// OPENCV with k1 = -0.5: h(r) = r (1 - 0.5 r^2) rises to h_max = 0.5443 at the fold
// r_fold = sqrt(2/3) and falls after it, so pixels with |xd| > h_max have no ray and pixels below
// it have two; only the one with r < r_fold is right.
TEST(CameraModels, StrongNegativeRadialDistortionConvergesOrFails) {
  const Camera camera = MakeCamera(M::kOpenCV, {500, 500, 320, 240, -0.5, 0.0, 0.0, 0.0});
  const double r_fold = std::sqrt(2.0 / 3.0);
  const double h_max = r_fold * (1.0 - 0.5 * r_fold * r_fold);
  int succeeded = 0;
  int failed = 0;
  for (const glm::dvec2& pixel : PixelGrid(camera, 40)) {
    const double rd = glm::length(pixel - glm::dvec2(320, 240)) / 500.0;
    const auto ray = camera.CamFromImage(pixel);
    if (ray.has_value()) {
      ++succeeded;
      EXPECT_LT(std::hypot(ray->x, ray->y), r_fold) << pixel.x << ", " << pixel.y;
      EXPECT_TRUE(RoundTrip(camera, pixel));
      EXPECT_LE(rd, h_max);
    } else {
      ++failed;
      EXPECT_GT(rd, h_max * (1 - 1e-3)) << "spurious failure at " << pixel.x << ", " << pixel.y;
    }
  }
  EXPECT_GT(succeeded, 0);
  EXPECT_GT(failed, 0);
}

TEST(CameraModels, StrongPositiveRadialDistortionAlwaysConverges) {
  const Camera camera = MakeCamera(M::kOpenCV, {500, 500, 320, 240, 0.5, 0.0, 0.0, 0.0});
  for (const glm::dvec2& pixel : PixelGrid(camera, 40)) EXPECT_TRUE(RoundTrip(camera, pixel));
  // Far outside the image too: h(r) = r (1 + 0.5 r^2) is monotonic.
  EXPECT_TRUE(RoundTrip(camera, glm::dvec2(320 + 500 * 20.0, 240 - 500 * 15.0), 1e-7));
}

// Independent check that a ray lies on the branch of the distortion through the principal
// point: the determinant of the (numerically differentiated) reference projection stays positive
// along the ray's segment from the optical axis.
bool OnMainBranchNumerically(const Camera& camera, const glm::dvec3& ray) {
  for (int i = 1; i <= 64; ++i) {
    const double t = i / 64.0;
    const glm::dvec3 p(t * ray.x, t * ray.y, 1.0);
    const double h = 1e-7 * (1.0 + std::hypot(p.x, p.y));
    const glm::dvec2 dx = ReferenceProject(camera, p + glm::dvec3(h, 0, 0)) -
                          ReferenceProject(camera, p - glm::dvec3(h, 0, 0));
    const glm::dvec2 dy = ReferenceProject(camera, p + glm::dvec3(0, h, 0)) -
                          ReferenceProject(camera, p - glm::dvec3(0, h, 0));
    if (!(dx.x * dy.y - dx.y * dy.x > 0.0)) return false;
  }
  return true;
}

TEST(CameraModels, RoundTripOverPixelGrid) {
  for (const Camera& camera : ModerateCameras()) {
    for (const glm::dvec2& pixel : PixelGrid(camera)) {
      EXPECT_TRUE(RoundTrip(camera, pixel)) << Name(camera) << " " << pixel.x << ", " << pixel.y;
      const auto ray = camera.CamFromImage(pixel);
      if (ray.has_value()) {
        EXPECT_TRUE(OnMainBranchNumerically(camera, *ray)) << Name(camera);
      }
    }
  }
}

TEST(CameraModels, StrongDistortionWithTangentialTermsNeverLies) {
  for (const Camera& camera :
       {MakeCamera(M::kOpenCV, {500, 500, 320, 240, -0.5, 0.1, 0.05, -0.05}),
        MakeCamera(M::kOpenCV, {500, 500, 320, 240, 0.5, -0.2, -0.08, 0.03}),
        MakeCamera(M::kFullOpenCV,
                   {500, 500, 320, 240, -0.5, 0.1, 0.02, -0.02, 0.01, 0.3, -0.1, 0.02}),
        MakeCamera(M::kThinPrismFisheye,
                   {250, 250, 320, 240, -0.3, 0.05, 0.02, -0.02, 0.0, 0.0, 0.01, -0.01})}) {
    int succeeded = 0;
    for (const glm::dvec2& pixel : PixelGrid(camera, 40)) {
      if (!RoundTrip(camera, pixel)) continue;
      ++succeeded;
      EXPECT_TRUE(OnMainBranchNumerically(camera, *camera.CamFromImage(pixel)))
          << Name(camera) << " " << pixel.x << ", " << pixel.y;
    }
    EXPECT_TRUE(RoundTrip(camera, glm::dvec2(320, 240))) << Name(camera);
    EXPECT_GT(succeeded, 41 * 41 / 4) << Name(camera);
  }
}

// Off-axis angle of the ray whose equidistant-plane radius is theta_d, for
// theta_d = theta (1 + k1 theta^2 + k2 theta^4), by bisection on [0, pi/2] (independent of the
// Newton solver under test). Returns a value > pi/2 if there is none below 90 degrees.
double SolveFisheyeTheta(double theta_d, double k1, double k2) {
  auto g = [&](double t) { return t * (1 + k1 * t * t + k2 * t * t * t * t); };
  double lo = 0.0;
  double hi = kPi / 2;
  if (g(hi) < theta_d) return kPi;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) < theta_d ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(CameraModels, FisheyeWideAnglesConvergeOrFail) {
  // The image corner is about 100 degrees off axis; the polynomials below are monotonic on
  // [0, 90 deg], so every pixel inside 90 degrees has exactly one ray.
  const double f = 400.0 / 1.75;
  const double k1 = -0.02;
  const double k2 = 0.001;
  for (const Camera& camera :
       {MakeCamera(M::kOpenCVFisheye, {f, f, 320, 240, k1, k2, 0.0, 0.0}),
        MakeCamera(M::kRadialFisheye, {f, 320, 240, k1, k2}),
        MakeCamera(M::kSimpleRadialFisheye, {f, 320, 240, k1}),
        MakeCamera(M::kThinPrismFisheye, {f, f, 320, 240, k1, k2, 0, 0, 0, 0, 0, 0})}) {
    const double k2_here = camera.model == M::kSimpleRadialFisheye ? 0.0 : k2;
    for (const glm::dvec2& pixel : PixelGrid(camera, 40)) {
      const double theta_d = glm::length(pixel - glm::dvec2(320, 240)) / f;
      const double theta = SolveFisheyeTheta(theta_d, k1, k2_here);
      const auto ray = camera.CamFromImage(pixel);
      if (theta < 89.5 * kPi / 180) {
        ASSERT_TRUE(ray.has_value()) << Name(camera) << " " << pixel.x << ", " << pixel.y;
        EXPECT_NEAR(std::atan(std::hypot(ray->x, ray->y)), theta, 1e-9) << Name(camera);
        EXPECT_TRUE(RoundTrip(camera, pixel));
      } else if (theta > kPi / 2) {
        EXPECT_FALSE(ray.has_value()) << Name(camera) << " " << pixel.x << ", " << pixel.y;
      } else if (ray.has_value()) {
        EXPECT_TRUE(RoundTrip(camera, pixel, 1e-7));
      }
    }
    // A point 80 degrees off axis projects and comes back.
    const double t80 = std::tan(80.0 * kPi / 180);
    const glm::dvec3 p(t80 * 0.6, t80 * 0.8, 1.0);
    const auto pixel = camera.ImageFromCam(p);
    ASSERT_TRUE(pixel.has_value());
    const auto ray = camera.CamFromImage(*pixel);
    ASSERT_TRUE(ray.has_value()) << Name(camera);
    EXPECT_NEAR(ray->x, p.x, 1e-8 * t80) << Name(camera);
    EXPECT_NEAR(ray->y, p.y, 1e-8 * t80) << Name(camera);
  }
}

TEST(CameraModels, FovWideAnglesConvergeOrFail) {
  // r = tan(rd omega) / (2 tan(omega / 2)): 90 degrees at rd = pi / (2 omega).
  const double omega = 1.2;
  const double f = 400.0 / (0.5 * kPi / omega * 1.1);  // corner just past 90 degrees
  const Camera camera = MakeCamera(M::kFOV, {f, f, 320, 240, omega});
  for (const glm::dvec2& pixel : PixelGrid(camera, 40)) {
    const double rd = glm::length(pixel - glm::dvec2(320, 240)) / f;
    const auto ray = camera.CamFromImage(pixel);
    if (rd * omega < 0.99 * kPi / 2) {
      ASSERT_TRUE(ray.has_value()) << pixel.x << ", " << pixel.y;
      EXPECT_NEAR(std::hypot(ray->x, ray->y), std::tan(rd * omega) / (2 * std::tan(omega / 2)),
                  1e-9 * (1 + std::hypot(ray->x, ray->y)));
      EXPECT_TRUE(RoundTrip(camera, pixel));
    } else if (rd * omega >= kPi / 2) {
      EXPECT_FALSE(ray.has_value()) << pixel.x << ", " << pixel.y;
    }
  }
}

// Each model with its moderate distortion, under intrinsics that stress the numerics.
TEST(CameraModels, ExtremeIntrinsicsAndImageSizes) {
  struct Variant {
    std::string what;
    uint64_t width, height;
    double focal, cx, cy;
    bool all_must_succeed;
  };
  const std::vector<Variant> variants = {
      {"principal point far off centre", 640, 480, 50000.0, -1280.0, 1440.0, true},
      {"focal 0.1x image", 640, 480, 64.0, 320.0, 240.0, false},
      {"focal 100x image", 640, 480, 64000.0, 320.0, 240.0, true},
      {"1x1 image", 1, 1, 1.2, 0.5, 0.5, true},
      {"16000 px wide", 16000, 12000, 12500.0, 8000.0, 6000.0, true},
  };
  for (const Variant& variant : variants) {
    for (Camera camera : ModerateCameras()) {
      camera.width = variant.width;
      camera.height = variant.height;
      const CameraModelInfo& info = GetCameraModel(camera.model);
      for (const int i : info.focal_idxs) camera.params[i] = variant.focal;
      camera.params[info.pp_idxs[0]] = variant.cx;
      camera.params[info.pp_idxs[1]] = variant.cy;
      EXPECT_DOUBLE_EQ(camera.MeanFocalLength(), variant.focal);
      EXPECT_EQ(camera.PrincipalPointX(), variant.cx);
      EXPECT_EQ(camera.PrincipalPointY(), variant.cy);
      int succeeded = 0;
      for (const glm::dvec2& pixel : PixelGrid(camera, 16)) {
        const bool ok = RoundTrip(camera, pixel);
        succeeded += ok;
        if (variant.all_must_succeed) {
          EXPECT_TRUE(ok) << variant.what << " " << Name(camera) << " " << pixel.x << ", "
                          << pixel.y;
        }
      }
      EXPECT_GT(succeeded, 0) << variant.what << " " << Name(camera);
      // The principal point itself always unprojects to the optical axis.
      const auto axis = camera.CamFromImage(glm::dvec2(variant.cx, variant.cy));
      ASSERT_TRUE(axis.has_value()) << variant.what << " " << Name(camera);
      EXPECT_EQ(*axis, glm::dvec3(0.0, 0.0, 1.0));
    }
  }
}

TEST(Camera, IntrinsicsAccessors) {
  EXPECT_EQ(MakeCamera(M::kSimplePinhole, {500, 320, 240}).MeanFocalLength(), 500.0);
  EXPECT_EQ(MakeCamera(M::kPinhole, {500, 450, 320, 240}).MeanFocalLength(), 475.0);
  for (const Camera& camera : ModerateCameras()) {
    EXPECT_EQ(camera.PrincipalPointX(), 320.0) << Name(camera);
    EXPECT_EQ(camera.PrincipalPointY(), 240.0) << Name(camera);
    const double expected_focal = CameraModelHasSingleFocal(camera.model)
                                      ? camera.params[0]
                                      : 0.5 * (camera.params[0] + camera.params[1]);
    EXPECT_EQ(camera.MeanFocalLength(), expected_focal) << Name(camera);
  }
}

TEST(CameraDeathTest, AccessorsOnMalformedCameraAbort) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  Camera bad = MakeCamera(M::kOpenCV, {500, 450, 320});
  EXPECT_DEATH(bad.MeanFocalLength(), "3 parameters");
  EXPECT_DEATH(bad.PrincipalPointX(), "internal check failed");
}

}  // namespace
}  // namespace vdtm
