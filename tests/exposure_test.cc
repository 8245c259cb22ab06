// Exposure compensation (src/render/exposure.h): the estimated gains against the synthetic
// truth, the solve's robustness, the cache file, and what a source camera gives back.
#include "render/exposure.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "importers/image_io.h"
#include "importers/project.h"
#include "render/camera_view.h"
#include "render_io/project_render.h"
#include "render/renderer.h"
#include "synth/random.h"
#include "synth/synth.h"
#include "test_util.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::TempDir;

// truth/photos.txt: per photo name, the gain of each channel.
std::map<std::string, glm::vec3> TruthGains(const fs::path& capture) {
  std::ifstream in(capture / "truth/photos.txt");
  std::map<std::string, glm::vec3> gains;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string name, exposure, tree;
    glm::vec3 g;
    fields >> name >> exposure >> tree >> g.r >> g.g >> g.b;
    gains[name] = g;
  }
  return gains;
}

// Each channel divided by its geometric mean.
std::vector<glm::vec3> Normalised(std::vector<glm::vec3> gains) {
  glm::dvec3 log_mean(0.0);
  for (const glm::vec3& g : gains) log_mean += glm::log(glm::dvec3(g)) / static_cast<double>(gains.size());
  for (glm::vec3& g : gains) g /= glm::vec3(glm::exp(log_mean));
  return gains;
}

struct Recovery {
  double worst = 0.0;     // largest relative error of a normalised gain
  double untouched = 0.0; // the same for gains all 1 (what --exposure off leaves)
};

Recovery RecoverGains(double exposure_stops, double balance_stops, const std::string& tag) {
  const TempDir dir(tag);
  SynthOptions o = testing::SmallCapture(16, 240, 180, 1);
  o.exposure_variation = exposure_stops;
  o.white_balance_variation = balance_stops;
  GenerateSyntheticCapture(o, dir.path());
  ProjectOptions po;
  po.project_dir = dir.path();
  const Project project = LoadProject(po);
  Renderer renderer(*project.mesh, RenderOptions{});
  const PrepareReport report = AddProjectSources(project, {}, &renderer);
  EXPECT_GT(report.exposure.pairs, 16u);
  std::printf("%s: %zu pairs, %zu sample pairs, %.3f s\n", tag.c_str(), report.exposure.pairs,
              report.exposure.samples, report.exposure.seconds);
  const std::map<std::string, glm::vec3> truth_by_name = TruthGains(dir.path());
  std::vector<glm::vec3> truth;
  for (const std::string& name : report.names) truth.push_back(truth_by_name.at(name));
  truth = Normalised(truth);
  const std::vector<glm::vec3> estimated = Normalised(renderer.exposure_gains());
  Recovery r;
  for (size_t i = 0; i < truth.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      r.worst = std::max(r.worst, std::abs(estimated[i][c] / truth[i][c] - 1.0));
      r.untouched = std::max(r.untouched, std::abs(1.0 / truth[i][c] - 1.0));
    }
  }
  std::printf("%s: worst gain error %.2f %% (the variation itself: %.1f %%)\n", tag.c_str(),
              100.0 * r.worst, 100.0 * r.untouched);
  return r;
}

TEST(Exposure, GainsMatchTheSyntheticExposureWithinTwoPercent) {
  const Recovery r = RecoverGains(0.5, 0.0, "exposure_gain");
  EXPECT_GT(r.untouched, 0.15);  // the capture does vary
  EXPECT_LT(r.worst, 0.02);  // measured 1.30 % (worst photo and channel)
}

TEST(Exposure, GainsMatchTheSyntheticWhiteBalanceWithinTwoPercent) {
  const Recovery r = RecoverGains(0.25, 0.25, "exposure_balance");
  EXPECT_GT(r.untouched, 0.15);
  EXPECT_LT(r.worst, 0.02);  // measured 1.32 %
}

// Pair measurements of known log gains, a fifth of them wrong by a lot: Huber's IRLS keeps the
// gains, plain least squares would not.
TEST(Exposure, SolveIgnoresOutlyingPairs) {
  const int n = 12;
  SynthRng rng(14);
  std::vector<double> truth(n);
  double mean = 0.0;
  for (double& a : truth) mean += (a = rng.Uniform(-0.4, 0.4)) / n;
  for (double& a : truth) a -= mean;
  std::vector<LogRatio> pairs;
  int bad = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j || std::abs(i - j) > 3) continue;
      const bool outlier = (i * 7 + j) % 5 == 0;
      bad += outlier;
      pairs.push_back({i, j, truth[i] - truth[j] + (outlier ? 0.5 : rng.Uniform(-0.002, 0.002)), 100.0});
    }
  }
  ASSERT_GT(bad, 5);
  const std::vector<double> a = SolveLogGains(n, pairs);
  ExposureOptions plain;
  plain.iterations = 1;  // the first solve is plain least squares
  const std::vector<double> b = SolveLogGains(n, pairs, plain);
  double worst = 0.0, worst_plain = 0.0;
  for (int i = 0; i < n; ++i) {
    worst = std::max(worst, std::abs(a[i] - truth[i]));
    worst_plain = std::max(worst_plain, std::abs(b[i] - truth[i]));
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_GT(worst_plain, 0.03);
  double sum = 0.0;
  for (double x : a) sum += x;
  EXPECT_NEAR(sum, 0.0, 1e-9);  // geometric mean 1
}

TEST(Exposure, FileRoundTripsAndRefusesAnotherKey) {
  const TempDir dir("exposure_file");
  SourceKeyHasher h;
  h.AddString("a");
  const SourceKey key = h.Finish();
  const std::vector<std::string> names = {"one.png", "with space.jpg"};
  const std::vector<glm::vec3> gains = {{1.1f, 0.9f, 1.0f}, {0.5f, 2.0f, 1.25f}};
  const fs::path file = ExposureCachePath(dir.path(), key);
  WriteExposureFile(file, key, names, gains);
  std::vector<glm::vec3> read;
  std::string why;
  ASSERT_TRUE(ReadExposureFile(file, key, names, &read, &why)) << why;
  ASSERT_EQ(read.size(), 2u);
  for (size_t i = 0; i < 2; ++i) EXPECT_EQ(read[i], gains[i]);
  SourceKeyHasher other;
  other.AddString("b");
  EXPECT_FALSE(ReadExposureFile(file, other.Finish(), names, &read, &why));
  EXPECT_FALSE(ReadExposureFile(file, key, {"one.png", "other.jpg"}, &read, &why));
}

// Through the cache: the second renderer reads the first one's estimate; with exposure off every
// gain is 1; at a source camera the render is the photo divided by its gain.
TEST(Exposure, CachedOffAndAtASourceCamera) {
  const TempDir dir("exposure_cache");
  SynthOptions o = testing::SmallCapture(8, 120, 90, 1);
  o.exposure_variation = 0.5;
  GenerateSyntheticCapture(o, dir.path() / "capture");
  ProjectOptions po;
  po.project_dir = dir.path() / "capture";
  const Project project = LoadProject(po);
  SourceStoreOptions store;
  store.cache_dir = dir.path() / "cache";
  fs::create_directories(store.cache_dir);
  Renderer first(*project.mesh, RenderOptions{}, store);
  const PrepareReport a = AddProjectSources(project, {}, &first);
  EXPECT_FALSE(a.exposure.from_cache);
  Renderer second(*project.mesh, RenderOptions{}, store);
  const PrepareReport b = AddProjectSources(project, {}, &second);
  EXPECT_TRUE(b.exposure.from_cache);
  ASSERT_EQ(first.exposure_gains().size(), 8u);
  for (size_t i = 0; i < 8; ++i) EXPECT_EQ(first.exposure_gains()[i], second.exposure_gains()[i]);

  RenderOptions off;
  off.exposure = false;
  Renderer plain(*project.mesh, off, store);
  AddProjectSources(project, {}, &plain);
  for (const glm::vec3& g : plain.exposure_gains()) EXPECT_EQ(g, glm::vec3(1.0f));

  const Image& image = project.model.images[0];
  const ViewRender with = RenderCameraView(first, project.model.CameraOf(image), image.cam_from_world, 0, 0);
  const ViewRender without = RenderCameraView(plain, project.model.CameraOf(image), image.cam_from_world, 0, 0);
  const glm::vec3 gain = first.exposure_gains()[0];
  EXPECT_GT(std::abs(gain.r - 1.0f), 0.01f);
  int compared = 0;
  for (int y = 0; y < with.rgba.height; ++y) {
    for (int x = 0; x < with.rgba.width; ++x) {
      // Pixels the photo itself gives (its ULR weight ~1/epsilon), not masked ones others fill.
      const size_t i = static_cast<size_t>(y) * with.rgba.width + x;
      if (without.result.state[i] != PixelState::kColoured || without.result.top_source[i] != 0 ||
          without.result.total_weight[i] < 1e4f) continue;
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(with.rgba.at(x, y, c), without.rgba.at(x, y, c) / gain[c], 1e-5f) << x << "," << y;
      }
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000);
}

}  // namespace
}  // namespace vdtm
