// ImageFromCamT instantiated with ceres::Jet: it must compile and its derivatives with respect to
// the parameters and the point must match central finite differences of the double version.
// Ceres' jet.h includes "Eigen/Core", so this test needs Eigen's include directory
// (/usr/include/eigen3) on the path; where the build does not provide it the test is skipped.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "geometry/camera_models.h"
#include "testing/cameras.h"

#if __has_include(<Eigen/Core>)
#include <ceres/jet.h>
#define VDTM_HAVE_CERES_JET 1
#endif

namespace vdtm {
namespace {

#ifdef VDTM_HAVE_CERES_JET

constexpr int kMaxParams = 12;
constexpr int kNumDerivatives = kMaxParams + 3;  // parameters, then the point (x, y, z)
using Jet = ceres::Jet<double, kNumDerivatives>;

using Case = Camera;  // .model and .params

std::vector<Case> Cases() { return testing::ModerateCameras(); }

// d pixel / d (params, point) by central differences of the double instantiation.
void FiniteDifferences(const Case& c, const double* point, double jacobian[2][kNumDerivatives]) {
  const int n = static_cast<int>(c.params.size());
  for (int i = 0; i < n + 3; ++i) {
    std::vector<double> params = c.params;
    double p[3] = {point[0], point[1], point[2]};
    double& value = i < n ? params[i] : p[i - n];
    const double h = 1e-6 * std::max(1.0, std::abs(value));
    const double original = value;
    double plus[2], minus[2];
    value = original + h;
    EXPECT_TRUE(ImageFromCamT(c.model, params.data(), p, plus));
    value = original - h;
    EXPECT_TRUE(ImageFromCamT(c.model, params.data(), p, minus));
    const int column = i < n ? i : kMaxParams + (i - n);
    for (int r = 0; r < 2; ++r) jacobian[r][column] = (plus[r] - minus[r]) / (2 * h);
  }
}

TEST(CameraModelsJet, DerivativesMatchFiniteDifferences) {
  const std::vector<std::vector<double>> points = {
      {0.3, -0.2, 2.0}, {-1.1, 0.7, 1.5}, {0.004, 0.003, 1.0}, {2.0, 1.0, 0.8}};
  for (const Case& c : Cases()) {
    const int n = static_cast<int>(c.params.size());
    std::vector<Jet> params(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) params[i] = Jet(c.params[i], i);
    for (const std::vector<double>& point : points) {
      const Jet p[3] = {Jet(point[0], kMaxParams), Jet(point[1], kMaxParams + 1),
                        Jet(point[2], kMaxParams + 2)};
      Jet pixel[2];
      ASSERT_TRUE(ImageFromCamT(c.model, params.data(), p, pixel));
      double value[2];
      ASSERT_TRUE(ImageFromCamT(c.model, c.params.data(), point.data(), value));
      // Jet arithmetic may round differently (e.g. division through the reciprocal).
      EXPECT_NEAR(pixel[0].a, value[0], 1e-12 * std::abs(value[0]));
      EXPECT_NEAR(pixel[1].a, value[1], 1e-12 * std::abs(value[1]));
      double numeric[2][kNumDerivatives] = {};
      FiniteDifferences(c, point.data(), numeric);
      for (int r = 0; r < 2; ++r) {
        for (int i = 0; i < kNumDerivatives; ++i) {
          EXPECT_NEAR(pixel[r].v[i], numeric[r][i], 1e-5 * (1.0 + std::abs(numeric[r][i])))
              << "model " << static_cast<int>(c.model) << " row " << r << " column " << i;
        }
      }
    }
  }
}

TEST(CameraModelsJet, OnAxisDerivativesAreFinite) {
  // r = 0 exactly: the fisheye and FOV series keep the derivatives finite (no sqrt(0)).
  for (const Case& c : Cases()) {
    const int n = static_cast<int>(c.params.size());
    std::vector<Jet> params(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) params[i] = Jet(c.params[i], i);
    const Jet p[3] = {Jet(0.0, kMaxParams), Jet(0.0, kMaxParams + 1), Jet(1.0, kMaxParams + 2)};
    Jet pixel[2];
    ASSERT_TRUE(ImageFromCamT(c.model, params.data(), p, pixel));
    for (int r = 0; r < 2; ++r) {
      for (int i = 0; i < kNumDerivatives; ++i) EXPECT_TRUE(std::isfinite(pixel[r].v[i]));
    }
  }
}

TEST(CameraModelsJet, BehindCameraIsRejected) {
  const double params[3] = {500, 320, 240};
  const Jet jet_params[3] = {Jet(params[0]), Jet(params[1]), Jet(params[2])};
  const Jet p[3] = {Jet(0.1), Jet(0.2), Jet(-1.0)};
  Jet pixel[2];
  EXPECT_FALSE(ImageFromCamT(CameraModelId::kSimplePinhole, jet_params, p, pixel));
}

#else

TEST(CameraModelsJet, DerivativesMatchFiniteDifferences) {
  GTEST_SKIP() << "Eigen's include directory is not on this test's include path, so "
                  "<ceres/jet.h> cannot be included";
}

#endif

}  // namespace
}  // namespace vdtm
