// Model-based stereo (`vdtm relief`, relief/relief.h) on sample_project, the synthetic capture
// whose true mesh (synth/scene.h) has the recessed windows, door, pilasters and cornices its
// proxy lacks: the relief is recovered, the glossy panes get no spikes, and photos without
// texture (flat grey, or noise that no two photos share) leave the proxy as it is, without holes.
// Searched at 320 pixels to stay within a few seconds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>

#include "importers/image_io.h"
#include "importers/project.h"
#include "relief/relief.h"
#include "relief/stereo_view.h"
#include "relief/surface_error.h"
#include "render/rasterizer.h"
#include "synth/scene.h"
#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;
using test_util::TempDir;
using test_util::Vdtm;

const fs::path kSample = fs::path(VDTM_SOURCE_DIR) / "sample_project";

Project LoadFolder(const fs::path& folder) {
  ProjectOptions options;
  options.project_dir = folder;
  return LoadProject(options);
}

ReliefOptions FastOptions() {
  ReliefOptions options;
  options.stereo_size = 320;
  return options;
}

// Pixels of the photos (at `max_size`) the proxy covers and `mesh` does not: holes it made.
double NewHoleFraction(const Project& project, const TriangleMesh& mesh, int max_size = 320) {
  const LocalFrame frame = LocalFrameFor(*project.mesh);
  const LocalMesh proxy = LocalMesh::Make(*project.mesh, frame), refined = LocalMesh::Make(mesh, frame);
  size_t covered = 0, lost = 0;
  for (const Image& image : project.model.images) {
    const ViewCamera camera =
        ViewCamera::Make(IdealPinholeOf(project.model.CameraOf(image)).FitWithin(max_size), image.cam_from_world, frame);
    const GBuffer a = Rasterize(proxy, camera, GBufferContents::kDepthAndFace);
    const GBuffer b = Rasterize(refined, camera, GBufferContents::kDepthAndFace);
    for (size_t i = 0; i < a.face_id.size(); ++i) {
      if (!a.Covered(i)) continue;
      ++covered;
      if (!b.Covered(i)) ++lost;
    }
  }
  return covered > 0 ? double(lost) / covered : 0.0;
}

TEST(Relief, RecoversTheSampleReliefWithoutSpikesOnGlass) {
  const Project project = LoadFolder(kSample);
  ReliefOptions options = FastOptions();
  options.memory_budget = size_t{512} << 20;
  const ReliefResult result = RefineProxyRelief(project, options);
  EXPECT_LE(result.report.estimated_bytes, options.memory_budget);
  const SynthScene scene = BuildSynthScene();
  const SurfaceErrorTable all = CompareWithTruth(project, scene.mesh, {&*project.mesh, &result.mesh}, 320);
  std::printf("%s", all.Describe({"proxy", "refined"}).c_str());
  // Where the proxy is more than a pixel off the truth, the refined proxy is much closer (at
  // 320 pixels; at the photos' 640 the median drops from 0.26 to 0.04, docs/relief.md).
  ASSERT_GT(all.relief[0].pixels, 10000u);
  EXPECT_LT(all.relief[1].median, 0.7 * all.relief[0].median);
  EXPECT_LT(all.relief[1].p90, all.relief[0].p90);
  EXPECT_LT(all.all[1].p90, all.all[0].p90);
  // Flat surface stays flat: over every pixel the median error stays below a tenth of a pixel.
  EXPECT_LT(all.all[1].median_px, 0.1);

  std::vector<uint8_t> glass(scene.mesh.faces.size(), 0);
  for (size_t f = 0; f < glass.size(); ++f) glass[f] = scene.face_material[f] == SynthMaterial::kGlass;
  const SurfaceErrorTable panes =
      CompareWithTruth(project, scene.mesh, {&*project.mesh, &result.mesh}, 320, glass);
  ASSERT_GT(panes.all[0].pixels, 1000u);
  // The mirror-like panes: never farther from the truth than the proxy was.
  EXPECT_LE(panes.all[1].p90, panes.all[0].p90);
  EXPECT_LE(panes.all[1].median, panes.all[0].median);
  EXPECT_LT(NewHoleFraction(project, result.mesh), 1e-3);
  EXPECT_GT(result.report.vertices_moved, 0u);
}

// A copy of sample_project whose photos are replaced by `paint(photo index, pixels)`.
template <typename Paint>
fs::path RepaintedSample(const TempDir& dir, Paint paint) {
  const fs::path out = dir.path() / "capture";
  fs::create_directories(out / "images");
  fs::copy(kSample / "sparse", out / "sparse", fs::copy_options::recursive);
  fs::copy_file(kSample / "proxy.ply", out / "proxy.ply");
  const Project sample = LoadFolder(kSample);
  int index = 0;
  for (const Image& image : sample.model.images) {
    const Camera& camera = sample.model.CameraOf(image);
    FloatImage photo(static_cast<int>(camera.width), static_cast<int>(camera.height), 3);
    paint(index++, &photo);
    WriteImageLinear(out / "images" / image.name, photo);
  }
  return out;
}

TEST(Relief, UntexturedPhotosLeaveTheProxyAsItIs) {
  const TempDir dir("relief_flat");
  const fs::path project_dir = RepaintedSample(dir, [](int, FloatImage* p) {
    std::fill(p->data.begin(), p->data.end(), 0.3f);
  });
  const Project project = LoadFolder(project_dir);
  const ReliefResult result = RefineProxyRelief(project, FastOptions());
  EXPECT_EQ(result.report.vertices_moved, 0u);
  EXPECT_EQ(result.report.confident_fraction, 0.0);
  EXPECT_LT(NewHoleFraction(project, result.mesh), 1e-4);
}

TEST(Relief, NoiseNoTwoPhotosShareMovesAlmostNothing) {
  const TempDir dir("relief_noise");
  const fs::path project_dir = RepaintedSample(dir, [](int index, FloatImage* p) {
    std::mt19937 random(static_cast<uint32_t>(index + 1));
    std::uniform_real_distribution<float> grey(0.1f, 0.6f);
    for (size_t i = 0; i < p->data.size(); i += 3) p->data[i] = p->data[i + 1] = p->data[i + 2] = grey(random);
  });
  const Project project = LoadFolder(project_dir);
  const ReliefResult result = RefineProxyRelief(project, FastOptions());
  EXPECT_LT(result.report.area_moved, 0.01 * result.report.area_seen);
  EXPECT_LT(NewHoleFraction(project, result.mesh), 1e-3);
}

// A budget that holds the mesh, one key photo's search and its neighbours, and three pyramids
// more: fewer photos are searched at once, some loaded twice, the votes spilled to disk; the
// refined mesh is the unbudgeted one exactly, and the accounted peak stays within the budget.
TEST(Relief, ABudgetForAFewPyramidsGivesTheSameMesh) {
  const Project project = LoadFolder(kSample);
  ReliefOptions options = FastOptions();
  options.max_faces = 200000;  // the mesh is not what the budget limits here
  const ReliefResult full = RefineProxyRelief(project, options);
  EXPECT_EQ(full.report.pyramid_loads, full.report.photos);
  const LocalFrame frame = LocalFrameFor(*project.mesh);
  const std::vector<StereoShell> shells =
      MakeStereoShells(project, LocalMesh::Make(*project.mesh, frame), frame, options.stereo_size, options.levels);
  const size_t pyramid = shells[0].PyramidBytes();
  const TempDir dir("relief_budget");
  options.memory_budget = full.report.least_bytes + 3 * pyramid;
  options.scratch_dir = dir.path();
  const ReliefResult budgeted = RefineProxyRelief(project, options);
  std::printf("%s\nbudget %zu, pyramid %zu\n", budgeted.report.Describe().c_str(), options.memory_budget, pyramid);
  EXPECT_LT(options.memory_budget, full.report.peak_bytes);
  EXPECT_GT(budgeted.report.batches, full.report.batches);  // fewer key photos at once
  EXPECT_GT(budgeted.report.pyramid_loads, budgeted.report.photos);
  EXPECT_GT(budgeted.report.spilled_bytes, 0u);
  EXPECT_LE(budgeted.report.peak_bytes, options.memory_budget);
  EXPECT_EQ(budgeted.report.grid_faces, full.report.grid_faces);
  EXPECT_TRUE(budgeted.mesh.vertices == full.mesh.vertices);
  EXPECT_TRUE(budgeted.mesh.faces == full.mesh.faces);
  EXPECT_TRUE(fs::is_empty(dir.path()));  // the spill file is gone
}

TEST(Relief, CommandWritesAProxyAndRefusesToOverwriteItsInput) {
  const TempDir dir("relief_cli");
  const auto refused = RunCommand(Vdtm() + " relief " + Quote(kSample) + " -o " + Quote(kSample / "proxy.ply"));
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.err.find("proxy.ply"), std::string::npos) << refused.err;
  const auto budget = RunCommand(Vdtm() + " relief " + Quote(kSample) + " -o " + Quote(dir.path() / "r.ply") +
                                 " --memory-budget 1M");
  EXPECT_EQ(budget.exit_code, 1);
  EXPECT_NE(budget.err.find("--memory-budget"), std::string::npos) << budget.err;
  EXPECT_FALSE(fs::exists(dir.path() / "r.ply"));
}

}  // namespace
}  // namespace vdtm
