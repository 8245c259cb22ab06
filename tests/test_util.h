// Helpers for integration tests that run the vdtm binary.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

namespace vdtm::test_util {

struct CommandResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs `command` through /bin/sh, capturing stdout and stderr separately.
inline CommandResult RunCommand(const std::string& command) {
  static int counter = 0;
  const auto base = std::filesystem::temp_directory_path() /
                    ("vdtm_cmd_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
  const std::string out_path = base.string() + ".out";
  const std::string err_path = base.string() + ".err";
  const std::string full = command + " >" + out_path + " 2>" + err_path + " </dev/null";
  const int status = std::system(full.c_str());
  CommandResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = ReadText(out_path);
  result.err = ReadText(err_path);
  std::filesystem::remove(out_path);
  std::filesystem::remove(err_path);
  return result;
}

// Single-quoted for /bin/sh. (Built by append: GCC 12 warns falsely on "'" + s + "'", bug 105329.)
inline std::string Quote(const std::filesystem::path& path) {
  std::string quoted("'");
  return quoted.append(path.string()).append("'");
}

inline std::string Vdtm() { return Quote(VDTM_EXE); }

inline std::filesystem::path SharedDataset(const std::string& name) {
  return std::filesystem::path(VDTM_SOURCE_DIR) / ".." / "shared" / "datasets" / name;
}

// A fresh temporary folder, removed when the object goes away.
class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : path_(std::filesystem::temp_directory_path() /
              ("vdtm_" + tag + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// Cuts `path` to `fraction` of its bytes (a truncated download, a full disk elsewhere).
inline void Truncate(const std::filesystem::path& path, double fraction) {
  const std::string bytes = ReadText(path);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      << bytes.substr(0, static_cast<size_t>(static_cast<double>(bytes.size()) * fraction));
}

// `vdtm synth OUT` with the small capture most command tests use (8 photos, 160x120).
inline CommandResult SynthCapture(const std::filesystem::path& out) {
  return RunCommand(Vdtm() + " synth " + Quote(out) + " --photos 8 --size 160x120 --samples 1 --heldout 2");
}

// A test suite sharing one SynthCapture in a temporary folder tagged `Suite::kTag`: Project()
// is the capture, Out(name) a path beside it.
template <typename Suite>
class CaptureSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir(Suite::kTag);
    const CommandResult synth = SynthCapture(Project());
    ASSERT_EQ(synth.exit_code, 0) << synth.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::filesystem::path Project() { return dir_->path() / "capture"; }
  static std::filesystem::path Out(const std::string& name) { return dir_->path() / name; }
  static const std::filesystem::path& Dir() { return dir_->path(); }

 private:
  static inline TempDir* dir_ = nullptr;
};

// The name vdtm gives frame `i` of a fly-around of under 100000 frames: frame_00042.png.
inline std::string FrameName(int i) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%05d.png", i);
  return name;
}

// Frames in `video`'s first video stream, decoded and counted by ffprobe; -1 when it cannot tell.
inline int VideoFrameCount(const std::filesystem::path& video) {
  const CommandResult probe = RunCommand("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                         "stream=nb_read_frames -of csv=p=0 " + Quote(video));
  return probe.exit_code == 0 ? std::atoi(probe.out.c_str()) : -1;
}

inline bool HaveColmap() { return std::system("command -v colmap >/dev/null 2>&1") == 0; }

}  // namespace vdtm::test_util
