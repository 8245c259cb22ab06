// Encoding frames to video with the ffmpeg binary (Debian's ffmpeg; H.264 through libx264,
// yuv420p so that every player plays it). Outputs are written atomically.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/run_program.h"

namespace vdtm {

struct EncodeOptions {
  double fps = 30.0;
  int crf = 18;              // x264 constant rate factor: 18 is visually lossless
  std::string ffmpeg = "ffmpeg";
  bool Validate(std::string* why) const;
};

// `pattern` is an ffmpeg image-sequence pattern (frame_%05d.png) starting at frame 0.
// Throws InputError naming `output` (with the tail of ffmpeg's log) on failure.
void EncodeMp4(const std::string& pattern, const std::filesystem::path& output,
               const EncodeOptions& options);
// A small looping GIF preview (at most 480 px wide, 15 fps, palette per video).
void EncodeGif(const std::string& pattern, const std::filesystem::path& output,
               const EncodeOptions& options);

}  // namespace vdtm
