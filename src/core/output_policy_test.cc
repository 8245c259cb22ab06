#include "core/output_policy.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/error.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

class OutputPolicyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::weakly_canonical(fs::temp_directory_path()) / ("vdtm_policy_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "images");
    fs::create_directories(root_ / "sparse" / "0");
    fs::create_directories(root_ / "out");
    std::ofstream(root_ / "images" / "photo_01.png") << "png";
    std::ofstream(root_ / "proxy.ply") << "ply";
    policy_.AddInput(root_ / "images", "photos folder");
    policy_.AddInput(root_ / "sparse" / "0", "model folder");
    policy_.AddInput(root_ / "proxy.ply", "mesh file");
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string FileError(const fs::path& output, const std::string& flag = "-o") {
    try {
      policy_.CheckFile(output, flag);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  std::string FolderError(const fs::path& output, const std::string& flag) {
    try {
      policy_.CheckFolder(output, flag);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path root_;
  OutputPolicy policy_;
};

TEST_F(OutputPolicyTest, OutputsBesideTheInputsAreAllowed) {
  EXPECT_EQ(FileError(root_ / "out" / "view.png"), "");
  EXPECT_EQ(FileError(root_ / "proxy2.ply", "--other"), "");
  EXPECT_EQ(FolderError(root_ / "out" / "layers", "--layers"), "");
  EXPECT_EQ(FolderError(root_ / "imagesX", "--frames-dir"), "") << "a prefix of a name is not inside";
}

TEST_F(OutputPolicyTest, APhotoIsRefusedNamingBoth) {
  const fs::path photo = root_ / "images" / "photo_01.png";
  EXPECT_EQ(FileError(photo), photo.string() + ": -o lies inside the photos folder " +
                                  (root_ / "images").string() + "; vdtm never writes into its inputs");
}

TEST_F(OutputPolicyTest, TheMeshFileIsRefused) {
  EXPECT_EQ(FileError(root_ / "proxy.ply"), (root_ / "proxy.ply").string() + ": -o is the mesh file " +
                                                (root_ / "proxy.ply").string() +
                                                "; vdtm never writes into its inputs");
}

TEST_F(OutputPolicyTest, DotDotAndDotAreResolved) {
  const fs::path sneaky = root_ / "out" / ".." / "sparse" / "." / "0" / "images.txt";
  EXPECT_EQ(FileError(sneaky), sneaky.string() + ": -o lies inside the model folder " +
                                   (root_ / "sparse" / "0").string() + " (it resolves to " +
                                   (root_ / "sparse" / "0" / "images.txt").string() +
                                   "); vdtm never writes into its inputs");
}

TEST_F(OutputPolicyTest, SymbolicLinksAreResolved) {
  fs::create_directory_symlink(root_ / "images", root_ / "out" / "pics");
  const fs::path through = root_ / "out" / "pics" / "photo_01.png";
  EXPECT_EQ(FileError(through), through.string() + ": -o lies inside the photos folder " +
                                    (root_ / "images").string() + " (it resolves to " +
                                    (root_ / "images" / "photo_01.png").string() +
                                    "); vdtm never writes into its inputs");
  fs::create_symlink(root_ / "proxy.ply", root_ / "out" / "mesh.ply");
  EXPECT_NE(FileError(root_ / "out" / "mesh.ply").find("-o is the mesh file"), std::string::npos);
}

TEST_F(OutputPolicyTest, AHardLinkToAnInputIsThatInput) {
  fs::create_hard_link(root_ / "proxy.ply", root_ / "out" / "hard.ply");
  EXPECT_EQ(FileError(root_ / "out" / "hard.ply"), (root_ / "out" / "hard.ply").string() +
                                                       ": -o is the mesh file " +
                                                       (root_ / "proxy.ply").string() +
                                                       "; vdtm never writes into its inputs");
}

TEST_F(OutputPolicyTest, FoldersInsideInputsAreRefused) {
  EXPECT_EQ(FolderError(root_ / "images", "--layers"),
            (root_ / "images").string() + ": --layers is the photos folder " +
                (root_ / "images").string() + "; vdtm never writes into its inputs");
  EXPECT_NE(FolderError(root_ / "images" / "frames", "--frames-dir").find("--frames-dir lies inside the photos folder"),
            std::string::npos);
  EXPECT_NE(FolderError(root_ / "proxy.ply", "--frames-dir").find("--frames-dir is the mesh file"),
            std::string::npos);
}

TEST_F(OutputPolicyTest, TwoOutputsOnOneFileAreRefused) {
  EXPECT_EQ(FileError(root_ / "out" / "a.png", "-o"), "");
  EXPECT_EQ(FileError(root_ / "out" / "." / "a.png", "--overlay"),
            (root_ / "out" / "." / "a.png").string() + ": --overlay names the same file as -o");
}

TEST_F(OutputPolicyTest, AFileInsideAnEarlierOutputFolderIsRefused) {
  EXPECT_EQ(FolderError(root_ / "out" / "refined", "-o"), "");
  EXPECT_EQ(FileError(root_ / "out" / "refined" / "images.txt", "--json"),
            (root_ / "out" / "refined" / "images.txt").string() + ": --json lies inside the -o folder " +
                (root_ / "out" / "refined").string() + ", whose files the command writes");
  EXPECT_EQ(FileError(root_ / "out" / "report.json", "--json"), "") << "beside the folder is fine";
}

TEST_F(OutputPolicyTest, DevicesAreRefused) {
  EXPECT_EQ(FileError("/dev/full"),
            "/dev/full: is a character device, not a regular file; vdtm replaces only regular files");
}

}  // namespace
}  // namespace vdtm
