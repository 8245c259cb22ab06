// Every cost functor's autodiff Jacobian against ceres::GradientChecker's central differences,
// on the parameters' manifolds, for every camera model; a point behind the camera must make the
// functor return false (never NaN).
#include "refine/cost_functions.h"

#include <ceres/gradient_checker.h>
#include <ceres/manifold.h>
#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "refine/image_pyramid.h"
#include "testing/cameras.h"

namespace vdtm {
namespace {

using ModelCase = Camera;  // .model and .params

std::vector<ModelCase> Models() { return testing::ModerateCameras(); }

// A rotation of about 20 degrees about a skew axis, (w, x, y, z), unit.
std::vector<double> SkewRotation() {
  std::vector<double> q = {0.98, 0.1, -0.15, 0.07};
  double norm = 0.0;
  for (double v : q) norm += v * v;
  for (double& v : q) v /= std::sqrt(norm);
  return q;
}

// A smooth synthetic texture, 64 x 48, with structure at several scales.
std::vector<float> Texture(int w, int h) {
  std::vector<float> data(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      data[static_cast<size_t>(y) * w + x] = static_cast<float>(
          0.5 + 0.3 * std::sin(0.31 * x + 0.1 * y) + 0.15 * std::cos(0.23 * y - 0.05 * x));
    }
  }
  return data;
}

ceres::NumericDiffOptions DiffOptions() {
  // GradientChecker differentiates by Ridders' extrapolation; its default first step (1e-2 of
  // the value: several pixels) spans many knots of the bicubic image, whose second derivative
  // jumps there, so start the extrapolation from a step well inside one texel.
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-5;
  return options;
}

TEST(ReprojectionCost, PassesGradientCheckerForEveryModel) {
  ceres::QuaternionManifold quaternion;
  const std::vector<const ceres::Manifold*> manifolds = {&quaternion, nullptr, nullptr, nullptr};
  std::vector<double> rotation = SkewRotation();
  std::vector<double> center = {0.2, -0.1, -3.0};
  for (const ModelCase& m : Models()) {
    SCOPED_TRACE(GetCameraModel(m.model).name);
    std::unique_ptr<ceres::CostFunction> cost(ReprojectionCost::Create(m.model, 300.0, 200.0, 0.7));
    ceres::GradientChecker checker(cost.get(), &manifolds, DiffOptions());
    std::vector<double> params = m.params;
    for (const std::vector<double>& p :
         std::vector<std::vector<double>>{{0.3, -0.2, 0.5}, {-0.6, 0.4, 0.2}, {0.01, 0.02, 0.0}}) {
      std::vector<double> point = p;
      const double* blocks[] = {rotation.data(), center.data(), params.data(), point.data()};
      ceres::GradientChecker::ProbeResults results;
      EXPECT_TRUE(checker.Probe(blocks, 1e-6, &results)) << results.error_log;
      EXPECT_TRUE(results.return_value);
      for (int r = 0; r < 2; ++r) EXPECT_TRUE(std::isfinite(results.residuals[r]));
    }
  }
}

TEST(ReprojectionCost, PointBehindTheCameraReturnsFalseWithoutNaN) {
  const std::vector<double> identity = {1, 0, 0, 0};
  const std::vector<double> center = {0, 0, 0};
  ceres::QuaternionManifold quaternion;
  const std::vector<const ceres::Manifold*> manifolds = {&quaternion, nullptr, nullptr, nullptr};
  for (const ModelCase& m : Models()) {
    SCOPED_TRACE(GetCameraModel(m.model).name);
    std::unique_ptr<ceres::CostFunction> cost(ReprojectionCost::Create(m.model, 300.0, 200.0));
    for (const std::vector<double>& point :
         std::vector<std::vector<double>>{{0.1, 0.2, -1.0}, {0.0, 0.0, 0.0}, {1.0, 1.0, -1e-12}}) {
      const double* blocks[] = {identity.data(), center.data(), m.params.data(), point.data()};
      double residuals[2] = {123.0, 456.0};
      EXPECT_FALSE(cost->Evaluate(blocks, residuals, nullptr));
      // Untouched, so never NaN.
      EXPECT_EQ(residuals[0], 123.0);
      EXPECT_EQ(residuals[1], 456.0);
      ceres::GradientChecker checker(cost.get(), &manifolds, DiffOptions());
      ceres::GradientChecker::ProbeResults results;
      EXPECT_FALSE(checker.Probe(blocks, 1e-6, &results));
      EXPECT_FALSE(results.return_value);
    }
  }
}

TEST(ReprojectionCost, ZeroAtTheTrueProjection) {
  const std::vector<double> rotation = SkewRotation();
  const std::vector<double> center = {0.2, -0.1, -3.0};
  const std::vector<double> params = {500, 450, 320, 240};
  const double point[3] = {0.3, -0.2, 0.5};
  // The expected pixel by hand: R (p - c), then pinhole.
  double relative[3] = {point[0] - center[0], point[1] - center[1], point[2] - center[2]};
  double in_cam[3];
  ceres::UnitQuaternionRotatePoint(rotation.data(), relative, in_cam);
  const double x = 500 * in_cam[0] / in_cam[2] + 320, y = 450 * in_cam[1] / in_cam[2] + 240;
  std::unique_ptr<ceres::CostFunction> cost(
      ReprojectionCost::Create(CameraModelId::kPinhole, x, y));
  const double* blocks[] = {rotation.data(), center.data(), params.data(), point};
  double residuals[2];
  ASSERT_TRUE(cost->Evaluate(blocks, residuals, nullptr));
  EXPECT_NEAR(residuals[0], 0.0, 1e-9);
  EXPECT_NEAR(residuals[1], 0.0, 1e-9);
}

TEST(PhotometricCost, PassesGradientCheckerForEveryModel) {
  const int w = 64, h = 48;
  const std::vector<float> texture = Texture(w, h);
  // The level is half the camera's resolution, so the scale path is exercised too.
  const PyramidLevelGrid level(texture.data(), w, h, 0.1, 0.1);
  ceres::QuaternionManifold quaternion;
  const std::vector<const ceres::Manifold*> manifolds = {&quaternion, nullptr, nullptr, nullptr};
  std::vector<double> rotation = SkewRotation();
  std::vector<double> center = {0.2, -0.1, -3.0};
  for (const ModelCase& m : Models()) {
    SCOPED_TRACE(GetCameraModel(m.model).name);
    for (const std::vector<double>& p :
         std::vector<std::vector<double>>{{0.3, -0.2, 0.5}, {-0.2, 0.1, 0.2}}) {
      std::unique_ptr<ceres::CostFunction> cost(
          PhotometricCost::Create(m.model, p.data(), &level, 0.05));
      ceres::GradientChecker checker(cost.get(), &manifolds, DiffOptions());
      std::vector<double> params = m.params;
      double colour = 0.4;
      const double* blocks[] = {rotation.data(), center.data(), params.data(), &colour};
      ceres::GradientChecker::ProbeResults results;
      EXPECT_TRUE(checker.Probe(blocks, 1e-5, &results)) << results.error_log;
      EXPECT_TRUE(std::isfinite(results.residuals[0]));
    }
  }
}

TEST(PhotometricCost, SampleBehindTheCameraReturnsFalseWithoutNaN) {
  const std::vector<float> texture = Texture(64, 48);
  const PyramidLevelGrid level(texture.data(), 64, 48, 0.1, 0.1);
  const std::vector<double> identity = {1, 0, 0, 0}, center = {0, 0, 0};
  const double sample[3] = {0.1, 0.2, -1.0};
  for (const ModelCase& m : Models()) {
    std::unique_ptr<ceres::CostFunction> cost(
        PhotometricCost::Create(m.model, sample, &level, 0.05));
    double colour = 0.5, residual = 7.0;
    const double* blocks[] = {identity.data(), center.data(), m.params.data(), &colour};
    EXPECT_FALSE(cost->Evaluate(blocks, &residual, nullptr));
    EXPECT_EQ(residual, 7.0);
  }
}

TEST(PhotometricCost, ReadsTheImageAtTheProjection) {
  // A level at full resolution: the residual at a pixel centre is the texel minus the colour.
  const int w = 64, h = 48;
  const std::vector<float> texture = Texture(w, h);
  const PyramidLevelGrid level(texture.data(), w, h, 1.0, 1.0);
  const std::vector<double> identity = {1, 0, 0, 0}, center = {0, 0, 0};
  const std::vector<double> params = {50, 50, 32, 24};
  // Pixel centre (10.5, 20.5) on the z = 2 plane.
  const double sample[3] = {(10.5 - 32) / 50 * 2, (20.5 - 24) / 50 * 2, 2.0};
  std::unique_ptr<ceres::CostFunction> cost(
      PhotometricCost::Create(CameraModelId::kPinhole, sample, &level, 1.0));
  double colour = 0.25, residual = 0.0;
  const double* blocks[] = {identity.data(), center.data(), params.data(), &colour};
  ASSERT_TRUE(cost->Evaluate(blocks, &residual, nullptr));
  EXPECT_NEAR(residual, texture[20 * w + 10] - 0.25, 1e-6);
}

TEST(PointToPlaneCost, PassesGradientChecker) {
  ceres::QuaternionManifold quaternion;
  const std::vector<const ceres::Manifold*> manifolds = {&quaternion, nullptr, nullptr};
  const double point[3] = {1.0, 2.0, 0.5};
  const double plane_point[3] = {0.8, 1.5, 0.1};
  const double n[3] = {0.0, 0.6, 0.8};
  std::unique_ptr<ceres::CostFunction> cost(PointToPlaneCost::Create(point, plane_point, n, 0.1));
  ceres::GradientChecker checker(cost.get(), &manifolds, DiffOptions());
  std::vector<double> rotation = SkewRotation();
  std::vector<double> translation = {0.1, -0.2, 0.3};
  double log_scale = 0.05;
  const double* blocks[] = {rotation.data(), translation.data(), &log_scale};
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(blocks, 1e-6, &results)) << results.error_log;
}

TEST(PointToPlaneCost, DistanceUnderIdentity) {
  const double point[3] = {1.0, 2.0, 0.5};
  const double plane_point[3] = {0.0, 0.0, 0.0};
  const double n[3] = {0.0, 0.0, 1.0};
  std::unique_ptr<ceres::CostFunction> cost(PointToPlaneCost::Create(point, plane_point, n, 0.5));
  const double identity[4] = {1, 0, 0, 0}, zero[3] = {0, 0, 0}, log_scale = 0.0;
  const double* blocks[] = {identity, zero, &log_scale};
  double residual = 0.0;
  ASSERT_TRUE(cost->Evaluate(blocks, &residual, nullptr));
  EXPECT_NEAR(residual, 1.0, 1e-12);  // 0.5 / 0.5
}

TEST(ScaledPointManifold, SatisfiesTheManifoldInvariantsAndScalesTheStep) {
  for (const double unit : {1.0, 3e11}) {
    const ScaledPointManifold manifold(unit);
    // A point as far as its unit (the numeric Jacobians need steps above its rounding).
    const ceres::Vector x = Eigen::Vector3d(4.0 * unit, -2.0, 0.5);
    const ceres::Vector delta = Eigen::Vector3d(0.25, -1.0, 2.0);
    const ceres::Vector y = Eigen::Vector3d(4.5 * unit, 1.0, -0.5);
    {
      using namespace ceres;  // the macro names Ceres' matchers and types unqualified
      EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9 * unit);
    }
    double moved[3];
    ASSERT_TRUE(manifold.Plus(x.data(), delta.data(), moved));
    EXPECT_DOUBLE_EQ(moved[1], -2.0 - unit);
  }
}

}  // namespace
}  // namespace vdtm
