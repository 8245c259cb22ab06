// COLMAP's dense workspace as a project, and big meshes simplified to what the photos resolve
// (issue 16). The workspace is built by `colmap image_undistorter` from sample_project; no stereo
// runs: the sample's proxy subdivided to 1.3M faces stands in as meshed-poisson.ply, with a
// closed back under the ground (a copy of the ground 0.5 m below it, which no photo can see),
// the original proxy as meshed-delaunay.ply and the sample's points as fused.ply. Renders of the
// held-out views from it must score as sample_project's own, simplified or not; and a real
// capture's (lund_door's) fitted proxy, subdivided, must score the same simplified or not.
//
// `slow`: the 1.3M-face mesh takes minutes under AddressSanitizer; the Release run runs it.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "geometry/mesh_subdivide.h"
#include "importers/colmap/colmap_io.h"
#include "importers/mesh/mesh_io.h"
#include "test_util.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;
using test_util::Quote;
using test_util::RunCommand;
using test_util::Vdtm;

const fs::path kSample = fs::path(VDTM_SOURCE_DIR) / "sample_project";
const fs::path kHeldOut = kSample / "truth" / "heldout" / "sparse" / "0";
constexpr int kLevels = 8;  // 20 faces * 4^8 = 1,310,720

double MeanCoveredPsnr(const fs::path& report_dir) {
  std::ifstream in(report_dir / "eval.json");
  return nlohmann::json::parse(in).at("mean").at("psnr_covered").get<double>();
}

// `vdtm eval` of the held-out views; the mean covered PSNR, and stdout in *out.
double EvalHeldOut(const fs::path& project, const fs::path& report, const std::string& flags,
                   std::string* out = nullptr) {
  const test_util::CommandResult r = RunCommand(Vdtm() + " eval " + Quote(project) + " --views " +
                                                Quote(kHeldOut) + " -o " + Quote(report) + " " + flags);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (out != nullptr) *out = r.out;
  return r.exit_code == 0 ? MeanCoveredPsnr(report) : -1.0;
}

class DenseWorkspace : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test_util::TempDir("dense_workspace");
    if (!test_util::HaveColmap()) return;
    const fs::path dense = Dense();
    const test_util::CommandResult undistort = RunCommand(
        "QT_QPA_PLATFORM=offscreen colmap image_undistorter --image_path " + Quote(kSample / "images") +
        " --input_path " + Quote(kSample / "sparse" / "0") + " --output_path " + Quote(dense) +
        " --output_type COLMAP");
    ASSERT_EQ(undistort.exit_code, 0) << undistort.out << undistort.err;
    ASSERT_TRUE(fs::exists(dense / "sparse" / "cameras.bin"));
    ASSERT_TRUE(fs::is_directory(dense / "stereo"));
    // The sample's masks (COLMAP's convention holds in the dense workspace too).
    fs::copy(kSample / "masks", dense / "masks", fs::copy_options::recursive);

    const TriangleMesh proxy = ReadMesh(kSample / "proxy.ply");
    TriangleMesh poisson = proxy;
    // The closed back: the ground (every vertex at z = 0) again 0.5 m below, facing down.
    for (const auto& face : proxy.faces) {
      bool ground = true;
      for (uint32_t v : face) ground = ground && proxy.vertices[v].z == 0.0;
      if (!ground) continue;
      const uint32_t first = static_cast<uint32_t>(poisson.vertices.size());
      for (int c = 2; c >= 0; --c) poisson.vertices.push_back(proxy.vertices[face[c]] - glm::dvec3(0, 0, 0.5));
      poisson.faces.push_back({first, first + 1, first + 2});
      ++back_faces_;
    }
    back_faces_ <<= 2 * kLevels;
    poisson = SubdivideMesh(poisson, kLevels);
    faces_ = poisson.faces.size();
    WritePly(dense / "meshed-poisson.ply", poisson);
    WritePly(dense / "meshed-delaunay.ply", proxy);
    const Reconstruction model = ReadReconstruction(kSample / "sparse" / "0");
    points_ = model.points3D.size();
    std::ofstream fused(dense / "fused.ply");
    fused << "ply\nformat ascii 1.0\nelement vertex " << points_
          << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    for (const Point3D& p : model.points3D) fused << p.xyz.x << ' ' << p.xyz.y << ' ' << p.xyz.z << '\n';
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!test_util::HaveColmap()) GTEST_SKIP() << "colmap not installed";
  }
  static fs::path Dense() { return dir_->path() / "dense"; }
  static fs::path Out(const std::string& name) { return dir_->path() / name; }

  static inline test_util::TempDir* dir_ = nullptr;
  static inline size_t faces_ = 0, back_faces_ = 0, points_ = 0;
};

TEST_F(DenseWorkspace, InfoNamesTheMeshesTheFusedPointsAndTheReduction) {
  const test_util::CommandResult info =
      RunCommand(Vdtm() + " info " + Quote(Dense()) + " --json --cache " + Quote(Out("cache")));
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const nlohmann::json j = nlohmann::json::parse(info.out);
  EXPECT_TRUE(j.at("usable").get<bool>());
  EXPECT_EQ(j["paths"]["sparse"].get<std::string>(), (Dense() / "sparse").string());
  EXPECT_EQ(j["paths"]["mesh"].get<std::string>(), (Dense() / "meshed-poisson.ply").string());
  EXPECT_EQ(j["mesh"]["not_used"][0].get<std::string>(), (Dense() / "meshed-delaunay.ply").string());
  EXPECT_EQ(j["mesh"]["faces"].get<size_t>(), faces_);
  EXPECT_EQ(j["fused_points"]["points"].get<size_t>(), points_);
  const nlohmann::json& render = j["mesh"]["render"];
  EXPECT_TRUE(render["reduced"].get<bool>());
  // The closed back and the ground beyond every frame are dropped; the planes collapse to a
  // fiftieth of the faces or fewer within the bound.
  EXPECT_GE(render["unseen_dropped"].get<size_t>(), back_faces_);
  EXPECT_LT(render["faces"].get<size_t>(), faces_ / 50);
  EXPECT_LE(render["error_pixels"].get<double>(), render["error_bound_pixels"].get<double>());
  EXPECT_TRUE(fs::exists(render["cache_file"].get<std::string>()));
  std::printf("dense workspace: %zu faces -> %zu unseen dropped -> %zu (error %.3g px)\n", faces_,
              render["unseen_dropped"].get<size_t>(), render["faces"].get<size_t>(),
              render["error_pixels"].get<double>());
}

TEST_F(DenseWorkspace, HeldOutViewsScoreAsTheSampleSimplifiedOrNot) {
  const double sample = EvalHeldOut(kSample, Out("eval_sample"), "--cache none");
  std::string reduced_out;
  const double reduced = EvalHeldOut(Dense(), Out("eval_dense"),
                                     "--cache " + Quote(Out("cache")), &reduced_out);
  EXPECT_NE(reduced_out.find("proxy     " + (Dense() / "meshed-poisson.ply").string() + ": " +
                             std::to_string(faces_) + " faces -> "),
            std::string::npos)
      << reduced_out;
  const double full = EvalHeldOut(Dense(), Out("eval_dense_all"), "--cache none --mesh-faces all");
  std::printf("held-out covered PSNR: sample_project %.3f dB, dense workspace simplified %.3f dB, "
              "all %zu faces %.3f dB\n",
              sample, reduced, faces_, full);
  EXPECT_NEAR(reduced, sample, 0.1);
  EXPECT_NEAR(reduced, full, 0.1);
}

// pipelines/photos_to_flyaround.sh --mesh with the dense workspace's mesh renders that workspace
// (the mesh is in its model's frame) and runs no COLMAP step.
TEST_F(DenseWorkspace, PipelineTakesTheDenseMeshAsItIs) {
  const fs::path script = fs::path(VDTM_SOURCE_DIR) / "pipelines" / "photos_to_flyaround.sh";
  const test_util::CommandResult run = RunCommand(
      "VDTM=" + Vdtm() + " bash " + Quote(script) + " " + Quote(Dense() / "images") + " " +
      Quote(Out("pipeline")) + " --mesh " + Quote(Dense() / "meshed-poisson.ply") +
      " -- --frames 2 --size 160x120 --cache " + Quote(Out("cache")));
  ASSERT_EQ(run.exit_code, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("lies in COLMAP's dense workspace"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("proxy     " + (Dense() / "meshed-poisson.ply").string() + ": " +
                         std::to_string(faces_) + " faces -> "),
            std::string::npos)
      << run.out;
  EXPECT_TRUE(fs::exists(Out("pipeline") / "flyaround.mp4"));
  EXPECT_FALSE(fs::exists(Out("pipeline") / "database.db"));
}

// lund_door (12 real photos): its fitted proxy subdivided past the auto threshold, scored by
// leave-one-out at 1/4 resolution with and without the reduction.
TEST_F(DenseWorkspace, RealCaptureScoresTheSameSimplified) {
  const fs::path lund = test_util::SharedDataset("lund_door");
  if (!fs::exists(lund)) GTEST_SKIP() << "dataset missing: " << lund;
  const fs::path proxy = Out("lund_proxy.ply"), fine = Out("lund_fine.ply");
  const test_util::CommandResult fit =
      RunCommand(Vdtm() + " proxy " + Quote(lund) + " -o " + Quote(proxy));
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  TriangleMesh mesh = ReadMesh(proxy);
  int levels = 0;
  while (mesh.faces.size() << (2 * levels) <= 200000) ++levels;
  mesh = SubdivideMesh(mesh, levels);
  WritePly(fine, mesh);
  const auto score = [&](const std::string& name, const std::string& flags, std::string* out) {
    const fs::path report = Out(name);
    const test_util::CommandResult r =
        RunCommand(Vdtm() + " eval " + Quote(lund) + " --mesh " + Quote(fine) +
                   " --leave-one-out --scale 0.25 --cache none -o " + Quote(report) + " " + flags);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    *out = r.out;
    return r.exit_code == 0 ? MeanCoveredPsnr(report) : -1.0;
  };
  std::string reduced_out, full_out;
  const double reduced = score("lund_reduced", "", &reduced_out);
  const double full = score("lund_all", "--mesh-faces all", &full_out);
  const size_t line = reduced_out.find("proxy     ");
  ASSERT_NE(line, std::string::npos) << reduced_out;
  std::printf("lund_door leave-one-out covered PSNR: %zu faces %.3f dB, simplified %.3f dB\n%s",
              mesh.faces.size(), full, reduced, reduced_out.substr(line).c_str());
  EXPECT_NEAR(reduced, full, 0.1);
}

}  // namespace
}  // namespace vdtm
