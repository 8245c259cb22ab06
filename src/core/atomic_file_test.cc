// Writes that fail must fail loudly and leave what was there: a full disk is simulated with
// RLIMIT_FSIZE (writes past the limit fail with EFBIG, exactly as a full disk fails with ENOSPC).
#include "core/atomic_file.h"

#include <csignal>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/error.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("vdtm_atomic_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    fs::permissions(dir_, fs::perms::owner_all);
    fs::remove_all(dir_);
  }
  std::string Read(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }
  size_t FilesIn(const fs::path& dir) {
    return static_cast<size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
  }
  std::string ErrorOf(const fs::path& destination, const std::string& content) {
    try {
      WriteFileAtomically(destination, [&](std::ostream& out) { out << content; });
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesAndReplaces) {
  const fs::path file = dir_ / "a.txt";
  EXPECT_EQ(ErrorOf(file, "one"), "");
  EXPECT_EQ(ErrorOf(file, "two"), "");
  EXPECT_EQ(Read(file), "two");
  EXPECT_EQ(FilesIn(dir_), 1u);
}

TEST_F(AtomicFileTest, FullDiskFailsWithTheReasonAndKeepsTheOldFile) {
  const fs::path file = dir_ / "big.bin";
  ASSERT_EQ(ErrorOf(file, "old content"), "");
  struct rlimit saved {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = saved;
  small.rlim_cur = 64 * 1024;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const std::string error = ErrorOf(file, std::string(1 << 20, 'x'));
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(error, file.string() + ": cannot write: File too large");
  EXPECT_EQ(Read(file), "old content");
  EXPECT_EQ(FilesIn(dir_), 1u) << "the temporary must be removed";
}

TEST_F(AtomicFileTest, RefusesADeviceAndLeavesIt) {
  EXPECT_EQ(ErrorOf("/dev/full", "x"),
            "/dev/full: is a character device, not a regular file; vdtm replaces only regular files");
  EXPECT_EQ(ErrorOf("/dev/null", "x"),
            "/dev/null: is a character device, not a regular file; vdtm replaces only regular files");
  struct stat info {};
  ASSERT_EQ(::stat("/dev/full", &info), 0);
  EXPECT_TRUE(S_ISCHR(info.st_mode));
}

TEST_F(AtomicFileTest, RefusesAFolder) {
  fs::create_directories(dir_ / "sub");
  EXPECT_EQ(ErrorOf(dir_ / "sub", "x"),
            (dir_ / "sub").string() + ": is a folder, not a regular file; vdtm replaces only regular files");
  EXPECT_TRUE(fs::is_directory(dir_ / "sub"));
}

TEST_F(AtomicFileTest, MissingFolderIsNamedWithoutTheTemporary) {
  const fs::path file = dir_ / "missing" / "out.png";
  EXPECT_EQ(ErrorOf(file, "x"), file.string() + ": folder " + (dir_ / "missing").string() + " does not exist");
}

TEST_F(AtomicFileTest, ParentThatIsAFileIsNamed) {
  std::ofstream(dir_ / "plain") << "x";
  const fs::path file = dir_ / "plain" / "out.png";
  EXPECT_EQ(ErrorOf(file, "x"), file.string() + ": " + (dir_ / "plain").string() + " is not a folder");
}

TEST_F(AtomicFileTest, ReadOnlyFolderGivesThePermissionReason) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes into read-only folders";
  fs::create_directories(dir_ / "ro");
  fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  const fs::path file = dir_ / "ro" / "out.txt";
  EXPECT_EQ(ErrorOf(file, "x"), file.string() + ": cannot create a file in " + (dir_ / "ro").string() +
                                    ": Permission denied");
  fs::permissions(dir_ / "ro", fs::perms::owner_all);
}

TEST_F(AtomicFileTest, SymbolicLinkIsKeptAndItsFileReplaced) {
  std::ofstream(dir_ / "real.txt") << "old";
  fs::create_symlink(dir_ / "real.txt", dir_ / "link.txt");
  EXPECT_EQ(ErrorOf(dir_ / "link.txt", "new"), "");
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.txt"));
  EXPECT_EQ(Read(dir_ / "real.txt"), "new");
}

TEST_F(AtomicFileTest, SymbolicLinkToADeviceIsRefused) {
  fs::create_symlink("/dev/full", dir_ / "full.png");
  EXPECT_EQ(ErrorOf(dir_ / "full.png", "x"),
            (dir_ / "full.png").string() +
                ": is a character device, not a regular file; vdtm replaces only regular files");
}

TEST_F(AtomicFileTest, ExternalWriterThatWritesNothingFails) {
  const fs::path file = dir_ / "video.mp4";
  AtomicOutput output(file);
  try {
    output.Commit();
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), file.string() + ": nothing was written (the writer left an empty file)");
  }
}

}  // namespace
}  // namespace vdtm
