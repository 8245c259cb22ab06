#include "importers/project.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "importers/image_io.h"
#include "importers/mesh/point_cloud.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// (Built with append: GCC 12 warns falsely on `"p" + std::to_string(i) + ".png"`, bug 105329.)
std::string PhotoName(int i) {
  std::string name("p");
  name.append(std::to_string(i)).append(".png");
  return name;
}

class ProjectTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("vdtm_project_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_ / "images");
    Reconstruction model;
    model.cameras.push_back(Camera{1, CameraModelId::kPinhole, 8, 6, {10, 10, 4, 3}});
    for (uint32_t i = 1; i <= 3; ++i) {
      Image image;
      image.image_id = i;
      image.camera_id = 1;
      image.name = PhotoName(static_cast<int>(i));
      image.cam_from_world.translation = glm::dvec3(0, 0, 5.0 + i);
      model.images.push_back(image);
    }
    WriteReconstruction(model, root_ / "sparse" / "0", ColmapFormat::kText);
    for (int i = 1; i <= 3; ++i) WritePhoto(PhotoName(i), 8, 6);
  }
  void TearDown() override { fs::remove_all(root_); }

  void WritePhoto(const std::string& name, int w, int h, bool blue_corner = false) {
    FloatImage photo(w, h, 3, 0.25f);
    if (blue_corner) {
      float* p = photo.pixel(0, 0);
      p[0] = 0.0f, p[1] = 0.0f, p[2] = 1.0f;
    }
    WriteImageLinear(root_ / "images" / name, photo);
  }

  Project Load() {
    ProjectOptions options;
    options.project_dir = root_;
    return LoadProject(options);
  }

  fs::path root_;
};

TEST_F(ProjectTest, ResolvesDefaultLayout) {
  const Project project = Load();
  EXPECT_EQ(project.paths.sparse_dir, root_ / "sparse" / "0");
  EXPECT_TRUE(project.paths.masks_dir.empty());
  EXPECT_TRUE(project.paths.mesh_path.empty());
  EXPECT_FALSE(project.mesh.has_value());
  EXPECT_EQ(project.model.images.size(), 3u);
  for (const ImageFileStatus& status : CheckImageFiles(project)) {
    EXPECT_EQ(status.state, ImageFileStatus::State::kOk) << status.message;
  }
}

TEST_F(ProjectTest, ModelDirectlyInSparse) {
  for (const char* file : {"cameras.txt", "images.txt", "points3D.txt"}) {
    fs::rename(root_ / "sparse" / "0" / file, root_ / "sparse" / file);
  }
  fs::remove(root_ / "sparse" / "0");
  EXPECT_EQ(Load().paths.sparse_dir, root_ / "sparse");
}

// COLMAP's dense workspace: the model directly in sparse/, stereo/, fused.ply and both meshes.
TEST_F(ProjectTest, DenseWorkspacePrefersPoissonThenDelaunay) {
  for (const char* file : {"cameras.txt", "images.txt", "points3D.txt"}) {
    fs::rename(root_ / "sparse" / "0" / file, root_ / "sparse" / file);
  }
  fs::remove(root_ / "sparse" / "0");
  fs::create_directories(root_ / "stereo" / "depth_maps");
  TriangleMesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.faces = {{0, 1, 2}};
  WritePly(root_ / "meshed-delaunay.ply", mesh);
  mesh.vertices.push_back({1, 1, 0});
  mesh.faces.push_back({1, 3, 2});
  WritePly(root_ / "meshed-poisson.ply", mesh);
  std::ofstream(root_ / "fused.ply") << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                                        "property float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n";

  Project project = Load();
  EXPECT_EQ(project.paths.sparse_dir, root_ / "sparse");
  EXPECT_EQ(project.paths.mesh_path, root_ / "meshed-poisson.ply");
  ASSERT_TRUE(project.mesh.has_value());
  EXPECT_EQ(project.mesh->faces.size(), 2u);
  ASSERT_EQ(project.paths.other_meshes.size(), 1u);
  EXPECT_EQ(project.paths.other_meshes[0], root_ / "meshed-delaunay.ply");
  EXPECT_EQ(project.paths.fused_path, root_ / "fused.ply");
  EXPECT_EQ(PlyVertexCount(project.paths.fused_path), 2u);

  fs::remove(root_ / "meshed-poisson.ply");
  project = Load();
  EXPECT_EQ(project.paths.mesh_path, root_ / "meshed-delaunay.ply");
  EXPECT_TRUE(project.paths.other_meshes.empty());

  // A proxy of the user's own wins over both.
  WritePly(root_ / "proxy.ply", mesh);
  project = Load();
  EXPECT_EQ(project.paths.mesh_path, root_ / "proxy.ply");
  ASSERT_EQ(project.paths.other_meshes.size(), 1u);
}

TEST_F(ProjectTest, MissingAndWrongSizeImagesAreReported) {
  fs::remove(root_ / "images" / "p2.png");
  WritePhoto("p3.png", 9, 6);
  const Project project = Load();
  const auto statuses = CheckImageFiles(project);
  ASSERT_EQ(statuses.size(), 3u);
  EXPECT_EQ(statuses[0].state, ImageFileStatus::State::kOk);
  EXPECT_EQ(statuses[1].state, ImageFileStatus::State::kMissing);
  EXPECT_EQ(statuses[1].message, (root_ / "images" / "p2.png").string() +
                                     ": image file not found (registered in the model as 'p2.png')");
  EXPECT_EQ(statuses[2].state, ImageFileStatus::State::kWrongSize);
  EXPECT_EQ(statuses[2].message,
            (root_ / "images" / "p3.png").string() + ": image is 9x6; its camera 1 expects 8x6");
}

TEST_F(ProjectTest, UnreadableImageIsReported) {
  std::ofstream(root_ / "images" / "p1.png") << "not a png";
  const auto statuses = CheckImageFiles(Load());
  EXPECT_EQ(statuses[0].state, ImageFileStatus::State::kUnreadable);
  EXPECT_EQ(statuses[0].message.rfind((root_ / "images" / "p1.png").string() + ": cannot read as an image", 0), 0u)
      << statuses[0].message;
}

TEST_F(ProjectTest, MissingImagesFolder) {
  fs::remove_all(root_ / "images");
  try {
    Load();
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (root_ / "images").string() +
                  ": images folder not found; expected the photographs here (or --images DIR)");
  }
}

TEST_F(ProjectTest, OverrideThatDoesNotExist) {
  ProjectOptions options;
  options.project_dir = root_;
  options.mesh_path = root_ / "nope.ply";
  try {
    LoadProject(options);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (root_ / "nope.ply").string() + ": --mesh names a file that does not exist");
  }
}

TEST_F(ProjectTest, MasksAndReservedBlueMakeValidity) {
  fs::create_directories(root_ / "masks");
  FloatImage mask(8, 6, 1, 1.0f);
  mask.at(7, 5) = 0.0f;  // black = ignore
  WriteImageLinear(root_ / "masks" / "p1.png.png", mask);
  WritePhoto("p1.png", 8, 6, /*blue_corner=*/true);
  const Project project = Load();
  ASSERT_EQ(project.paths.masks_dir, root_ / "masks");
  const Image& image = project.model.images[0];
  EXPECT_EQ(project.MaskPath(image), root_ / "masks" / "p1.png.png");
  EXPECT_TRUE(project.MaskPath(project.model.images[1]).empty());
  const FloatImage photo = ReadImageLinear(project.ImagePath(image));
  EXPECT_EQ(photo.at(0, 0, 2), 1.0f);  // pure blue survives decoding exactly
  const FloatImage validity = LoadValidity(project, image, photo);
  EXPECT_EQ(validity.at(0, 0), 0.0f);  // reserved blue
  EXPECT_EQ(validity.at(7, 5), 0.0f);  // mask
  EXPECT_EQ(validity.at(3, 3), 1.0f);
}

TEST_F(ProjectTest, MaskOfWrongSizeIsAnError) {
  fs::create_directories(root_ / "masks");
  WriteImageLinear(root_ / "masks" / "p1.png.png", FloatImage(4, 4, 1, 1.0f));
  const Project project = Load();
  const FloatImage photo = ReadImageLinear(project.ImagePath(project.model.images[0]));
  try {
    LoadValidity(project, project.model.images[0], photo);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (root_ / "masks" / "p1.png.png").string() +
                                         ": mask is 4x4; expected the photograph's size 8x6");
  }
}

TEST(ImageIo, SrgbRoundTripIsExactFor8Bit) {
  const fs::path path = fs::temp_directory_path() / ("vdtm_srgb_" + std::to_string(::getpid()) + ".png");
  FloatImage image(256, 1, 3);
  for (int x = 0; x < 256; ++x) {
    for (int c = 0; c < 3; ++c) image.at(x, 0, c) = SrgbToLinear(x / 255.0f);
  }
  WriteImageLinear(path, image);
  const FloatImage back = ReadImageLinear(path);
  fs::remove(path);
  ASSERT_EQ(back.width, 256);
  for (int x = 0; x < 256; ++x) EXPECT_EQ(back.at(x, 0, 1), image.at(x, 0, 1)) << x;
}

TEST(ImageIo, ExrKeepsLinearFloatAndAlpha) {
  const fs::path path = fs::temp_directory_path() / ("vdtm_linear_" + std::to_string(::getpid()) + ".exr");
  FloatImage image(3, 2, 4);
  for (size_t i = 0; i < image.data.size(); ++i) image.data[i] = 0.1f * static_cast<float>(i);
  WriteImageLinear(path, image);
  const ImageHeader header = ReadImageHeader(path);
  EXPECT_EQ(header.channels, 4);
  const FloatImage back = ReadImageLinear(path);
  fs::remove(path);
  EXPECT_FLOAT_EQ(back.at(2, 1, 0), image.at(2, 1, 0));
}

TEST(ImageIo, MissingFileNamesThePath) {
  try {
    ReadImageLinear("/nonexistent/x.png");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/x.png: image file not found");
  }
}

}  // namespace
}  // namespace vdtm
