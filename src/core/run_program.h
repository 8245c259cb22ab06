// Running a child process: the one place the library starts programs (ffmpeg for videos,
// gnuplot for plots).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace vdtm {

// Runs a program (no shell) with `args`; stdout+stderr go to `log_path`. Returns the exit
// status, or -1 when it could not be started.
int RunProgram(const std::string& program, const std::vector<std::string>& args,
               const std::filesystem::path& log_path);

}  // namespace vdtm
