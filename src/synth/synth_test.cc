#include "synth/synth.h"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "importers/mesh/mesh_io.h"
#include "testing/captures.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = fs::temp_directory_path() /
            ("vdtm_synth_test_" + tag + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + std::to_string(reinterpret_cast<uintptr_t>(this)));
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

SynthOptions Tiny() {
  SynthOptions o = testing::SmallCapture(8, 96, 72, 2);
  o.num_blue = 1;
  return o;
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::set<std::string> Files(const fs::path& root) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files.insert(fs::relative(e.path(), root).generic_string());
  }
  return files;
}

TEST(SynthOptions, ValidateNamesTheBadValue) {
  SynthOptions o;
  std::string why;
  EXPECT_TRUE(o.Validate(&why));
  o.samples = 0;
  EXPECT_FALSE(o.Validate(&why));
  EXPECT_NE(why.find("--samples"), std::string::npos);
  o = SynthOptions();
  o.camera_model = CameraModelId::kFOV;
  EXPECT_FALSE(o.Validate(&why));
  EXPECT_NE(why.find("--camera-model"), std::string::npos);
}

TEST(GenerateSyntheticCapture, SameSeedSameBytes) {
  const TempDir a("a"), b("b"), c("c");
  GenerateSyntheticCapture(Tiny(), a.path());
  GenerateSyntheticCapture(Tiny(), b.path());
  SynthOptions other = Tiny();
  other.seed = 2;
  GenerateSyntheticCapture(other, c.path());
  const auto files = Files(a.path());
  ASSERT_EQ(files, Files(b.path()));
  for (const std::string& f : files) EXPECT_EQ(Slurp(a.path() / f), Slurp(b.path() / f)) << f;
  EXPECT_NE(Slurp(a.path() / "images/photo_00.png"), Slurp(c.path() / "images/photo_00.png"));
}

TEST(GenerateSyntheticCapture, WritesTheProjectLayout) {
  const TempDir dir("layout");
  const SynthReport report = GenerateSyntheticCapture(Tiny(), dir.path());
  const auto files = Files(dir.path());
  for (const char* f : {"proxy.ply", "truth/scene.ply", "truth/photos.txt", "sparse/0/cameras.txt",
                        "sparse/0/images.txt", "sparse/0/points3D.txt",
                        "truth/heldout/sparse/0/cameras.txt", "truth/heldout/sparse/0/images.txt"}) {
    EXPECT_TRUE(files.count(f)) << f;
  }
  EXPECT_FALSE(files.count("truth/sparse/0/images.txt"));  // no perturbation, no separate truth
  EXPECT_EQ(report.photos, 8);
  EXPECT_EQ(report.heldout, 2);
  ASSERT_EQ(report.blue_photos.size(), 1u);

  const Reconstruction model = ReadReconstruction(dir.path() / "sparse/0");
  EXPECT_EQ(model.images.size(), 8u);
  EXPECT_EQ(model.points3D.size(), report.points);
  for (const Image& image : model.images) {
    const FloatImage photo = ReadImageLinear(dir.path() / "images" / image.name);
    EXPECT_EQ(photo.width, 96);
    const bool is_blue = image.name == report.blue_photos[0];
    EXPECT_EQ(fs::exists(dir.path() / "masks" / (image.name + ".png")), !is_blue) << image.name;
    int blue_pixels = 0;
    for (int y = 0; y < photo.height; ++y) {
      for (int x = 0; x < photo.width; ++x) {
        blue_pixels += photo.at(x, y, 0) == 0.0f && photo.at(x, y, 1) == 0.0f && photo.at(x, y, 2) == 1.0f;
      }
    }
    EXPECT_EQ(blue_pixels > 0, is_blue) << image.name;
  }
  // Masks are black exactly where the tree is: some, but never most, of a masked photo.
  ASSERT_FALSE(report.masked_photos.empty());
  const FloatImage mask = ReadImageRaw1(dir.path() / "masks" / (report.masked_photos[0] + ".png"));
  int black = 0;
  for (float v : mask.data) black += v == 0.0f;
  EXPECT_GT(black, 0);
  EXPECT_LT(black, static_cast<int>(mask.data.size()) / 2);

  const Reconstruction heldout = ReadReconstruction(dir.path() / "truth/heldout/sparse/0");
  ASSERT_EQ(heldout.images.size(), 2u);
  for (const Image& image : heldout.images) {
    EXPECT_TRUE(fs::exists(dir.path() / "truth/heldout/images" / image.name));
  }
  const TriangleMesh proxy = ReadMesh(dir.path() / "proxy.ply");
  const TriangleMesh truth = ReadMesh(dir.path() / "truth/scene.ply");
  EXPECT_GT(truth.faces.size(), 20 * proxy.faces.size());
}

TEST(GenerateSyntheticCapture, PerturbedModelKeepsTheTruthBeside) {
  const TempDir dir("noise");
  SynthOptions o = Tiny();
  o.pose_noise_deg = 0.5;
  o.pose_noise_frac = 0.01;
  o.focal_error = 0.02;
  o.exposure_variation = 0.5;
  o.binary = true;
  GenerateSyntheticCapture(o, dir.path());
  EXPECT_TRUE(fs::exists(dir.path() / "sparse/0/images.bin"));
  const Reconstruction noisy = ReadReconstruction(dir.path() / "sparse/0");
  const Reconstruction truth = ReadReconstruction(dir.path() / "truth/sparse/0");
  ASSERT_EQ(noisy.images.size(), truth.images.size());
  EXPECT_NEAR(noisy.cameras[0].params[0], 1.02 * truth.cameras[0].params[0], 1e-9);
  double shift = 0.0;
  for (size_t i = 0; i < truth.images.size(); ++i) {
    shift += glm::length(noisy.images[i].CenterInWorld() - truth.images[i].CenterInWorld());
    // Observations are what the true cameras see; only the poses are perturbed.
    ASSERT_EQ(noisy.images[i].points2D.size(), truth.images[i].points2D.size());
  }
  shift /= static_cast<double>(truth.images.size());
  EXPECT_GT(shift, 0.05);  // ~0.01 * 18.6 m * sqrt(3) on average
  EXPECT_LT(shift, 1.0);
  double error = 0.0;
  for (const Point3D& p : noisy.points3D) error += p.error;
  EXPECT_GT(error / static_cast<double>(noisy.points3D.size()), 0.1);
  for (const Point3D& p : truth.points3D) EXPECT_LT(p.error, 1e-9);

  std::istringstream photos(Slurp(dir.path() / "truth/photos.txt"));
  std::string line;
  std::set<std::string> gains;
  while (std::getline(photos, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::string name, gain, tree;
    fields >> name >> gain >> tree;
    gains.insert(gain);
  }
  EXPECT_EQ(gains.size(), 8u);  // every photo has its own exposure
}

TEST(GenerateSyntheticCapture, RefusesANonEmptyFolder) {
  const TempDir dir("busy");
  fs::create_directories(dir.path());
  std::ofstream(dir.path() / "keep.txt") << "mine";
  EXPECT_THROW(GenerateSyntheticCapture(Tiny(), dir.path()), InputError);
  EXPECT_EQ(Slurp(dir.path() / "keep.txt"), "mine");
}

}  // namespace
}  // namespace vdtm
