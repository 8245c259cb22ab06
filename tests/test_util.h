// Helpers for integration tests that run the vdtm binary.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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

inline bool HaveColmap() { return std::system("command -v colmap >/dev/null 2>&1") == 0; }

}  // namespace vdtm::test_util
