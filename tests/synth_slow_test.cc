// The committed sample_project against the generator, vdtm info, and the real COLMAP binary.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>
#include <nlohmann/json.hpp>

#include "importers/colmap/colmap_io.h"
#include "scene/reconstruction.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

const fs::path kSample = fs::path(VDTM_SOURCE_DIR) / "sample_project";

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    path_ = fs::temp_directory_path() /
            ("vdtm_synth_it_" + tag + "_" + std::to_string(static_cast<long>(::getpid())));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Single-quoted for the shell (paths here never contain quotes).
std::string Quote(const fs::path& p) {
  std::string quoted = "'";
  quoted += p.string();
  quoted += '\'';
  return quoted;
}

// Runs a shell command with output to `log`; returns the exit status.
int RunShell(const std::string& command, const fs::path& log) {
  const int status = std::system((command + " > " + Quote(log) + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string Tail(const fs::path& path, size_t chars = 2000) {
  const std::string s = Slurp(path);
  return s.size() > chars ? s.substr(s.size() - chars) : s;
}

std::set<std::string> Files(const fs::path& root) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.is_regular_file()) files.insert(fs::relative(e.path(), root).generic_string());
  }
  return files;
}

// Decoded 8-bit pixels: PNG bytes may differ between zlib versions while the image is the same.
std::vector<unsigned char> Pixels(const fs::path& path, int* w, int* h, int* c) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  *w = spec.width;
  *h = spec.height;
  *c = spec.nchannels;
  std::vector<unsigned char> pixels(static_cast<size_t>(spec.width) * spec.height * spec.nchannels);
  in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, pixels.data());
  in->close();
  return pixels;
}

TEST(SampleProject, RegeneratesIdentically) {
  ASSERT_TRUE(fs::exists(kSample / "sparse/0")) << "sample_project is missing from " << kSample;
  const TempDir dir("regen");
  const fs::path out = dir.path() / "sample";
  ASSERT_EQ(RunShell(std::string(VDTM_EXE) + " synth " + Quote(out), dir.path() / "synth.log"), 0)
      << Tail(dir.path() / "synth.log");
  std::set<std::string> committed = Files(kSample);
  committed.erase("README.md");
  const std::set<std::string> generated = Files(out);
  ASSERT_EQ(committed, generated);
  for (const std::string& f : committed) {
    if (fs::path(f).extension() == ".png") {
      int w1 = 0, h1 = 0, c1 = 0, w2 = 0, h2 = 0, c2 = 0;
      const auto a = Pixels(kSample / f, &w1, &h1, &c1);
      const auto b = Pixels(out / f, &w2, &h2, &c2);
      ASSERT_FALSE(a.empty()) << f;
      EXPECT_EQ(std::tie(w1, h1, c1), std::tie(w2, h2, c2)) << f;
      EXPECT_TRUE(a == b) << f << " differs from the generator's output";
    } else {
      EXPECT_TRUE(Slurp(kSample / f) == Slurp(out / f)) << f << " differs from the generator's output";
    }
  }
}

TEST(SampleProject, LoadsWithVdtmInfoWithoutWarnings) {
  const TempDir dir("info");
  const fs::path json = dir.path() / "info.json";
  ASSERT_EQ(RunShell(std::string(VDTM_EXE) + " info " + Quote(kSample) + " --json", json), 0)
      << Tail(json);
  const auto report = nlohmann::json::parse(Slurp(json));
  EXPECT_TRUE(report["usable"].get<bool>());
  EXPECT_TRUE(report["warnings"].empty()) << report["warnings"].dump();
  EXPECT_EQ(report["images"]["registered"].get<int>(), 24);
  EXPECT_EQ(report["images"]["masks_found"].get<int>(), 22);  // two photos are painted blue
  EXPECT_GT(report["points3D"]["count"].get<int>(), 1000);
}

// Real structure from motion on the synthetic photographs: every photo must register, and after
// a similarity alignment to the true centres (model_aligner) the recovered centres must agree
// with the truth: each within 3% of the scene size (18.6 m, so 0.56 m at ~18 m distance), and on
// average within 1% (0.19 m). Measured when this was written: mean 0.095 m, max 0.34 m. The
// feature settings (affine shape, domain-size pooling, guided matching) are COLMAP's documented
// options for wide baselines: the photos are 26-36 degrees apart on their rings.
TEST(SampleProject, ColmapRecoversThePoses) {
  if (std::system("command -v colmap > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "colmap is not installed (cmake/setup.sh installs it); COLMAP test skipped";
  }
  setenv("QT_QPA_PLATFORM", "offscreen", 1);
  const TempDir dir("colmap");
  const fs::path db = dir.path() / "database.db";
  const fs::path sparse = dir.path() / "sparse";
  const fs::path aligned = dir.path() / "aligned";
  fs::create_directories(sparse);
  fs::create_directories(aligned);
  const Reconstruction truth = ReadReconstruction(kSample / "sparse/0");
  const Camera& camera = truth.cameras.at(0);
  char params[128];
  std::snprintf(params, sizeof(params), "%.10g,%.10g,%.10g,%.10g", camera.params[0],
                camera.params[1], camera.params[2], camera.params[3]);

  const std::string colmap = "colmap ";
  ASSERT_EQ(RunShell(colmap + "feature_extractor --database_path " + Quote(db) + " --image_path " +
                    Quote(kSample / "images") + " --ImageReader.mask_path " +
                    Quote(kSample / "masks") +
                    " --ImageReader.single_camera 1 --ImageReader.camera_model PINHOLE"
                    " --ImageReader.camera_params " + params +
                    " --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads 2"
                    " --SiftExtraction.estimate_affine_shape 1"
                    " --SiftExtraction.domain_size_pooling 1",
                dir.path() / "features.log"),
            0)
      << Tail(dir.path() / "features.log");
  ASSERT_EQ(RunShell(colmap + "exhaustive_matcher --database_path " + Quote(db) +
                    " --SiftMatching.use_gpu 0 --SiftMatching.num_threads 2"
                    " --SiftMatching.guided_matching 1",
                dir.path() / "matcher.log"),
            0)
      << Tail(dir.path() / "matcher.log");
  ASSERT_EQ(RunShell(colmap + "mapper --database_path " + Quote(db) + " --image_path " +
                    Quote(kSample / "images") + " --output_path " + Quote(sparse) +
                    " --Mapper.num_threads 2"
                    // Wide baselines give fewer inliers per photo: with COLMAP's defaults (30
                    // inliers, ratio 0.25) the ring split into models of 14 and 24 photos in 3 of
                    // 3 mapper runs on the pipeline's database of these photos, with these in 0 of 3.
                    " --Mapper.abs_pose_min_num_inliers 15"
                    " --Mapper.abs_pose_min_inlier_ratio 0.15",
                dir.path() / "mapper.log"),
            0)
      << Tail(dir.path() / "mapper.log");

  // The largest model the mapper wrote.
  fs::path best;
  size_t best_images = 0;
  for (const auto& e : fs::directory_iterator(sparse)) {
    const Reconstruction model = ReadReconstruction(e.path());
    if (model.images.size() > best_images) {
      best_images = model.images.size();
      best = e.path();
    }
  }
  ASSERT_FALSE(best.empty()) << Tail(dir.path() / "mapper.log");
  EXPECT_EQ(best_images, truth.images.size()) << "not every photo registered";

  {
    std::ofstream ref(dir.path() / "true_centres.txt");
    ref.precision(17);
    for (const Image& image : truth.images) {
      const glm::dvec3 c = image.CenterInWorld();
      ref << image.name << ' ' << c.x << ' ' << c.y << ' ' << c.z << '\n';
    }
  }
  const double scene_size = 18.6;
  const double max_tolerance = 0.03 * scene_size;
  const double mean_tolerance = 0.01 * scene_size;
  char max_error[32];
  std::snprintf(max_error, sizeof(max_error), "%.6g", max_tolerance);
  ASSERT_EQ(RunShell(colmap + "model_aligner --input_path " + Quote(best) + " --output_path " +
                    Quote(aligned) + " --ref_images_path " + Quote(dir.path() / "true_centres.txt") +
                    " --ref_is_gps 0 --alignment_type custom --robust_alignment 1"
                    " --robust_alignment_max_error " + max_error,
                dir.path() / "aligner.log"),
            0)
      << Tail(dir.path() / "aligner.log");

  // vdtm reads what COLMAP really writes.
  Reconstruction recovered = ReadReconstruction(aligned);
  recovered.RebuildIndex();
  double worst = 0.0, sum = 0.0;
  int compared = 0;
  for (const Image& image : truth.images) {
    const Image* found = recovered.FindImageByName(image.name);
    if (found == nullptr) {
      ADD_FAILURE() << image.name << " did not register";
      continue;
    }
    const double error = glm::length(found->CenterInWorld() - image.CenterInWorld());
    EXPECT_LT(error, max_tolerance) << image.name;
    worst = std::max(worst, error);
    sum += error;
    ++compared;
  }
  ASSERT_GT(compared, 0);
  EXPECT_LT(sum / compared, mean_tolerance);
  std::printf("COLMAP: %d of %zu photos registered; centre error mean %.4f m (tolerance %.3f), "
              "max %.4f m (tolerance %.3f)\n",
              compared, truth.images.size(), sum / compared, mean_tolerance, worst, max_tolerance);
}

}  // namespace
}  // namespace vdtm
