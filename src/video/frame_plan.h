// Which frames of a fly-around this process renders, under which names, and which are done.
// Frames are independent: `--frames-range A:B` and `--shard I/N` pick subsets with the same file
// names, so many processes or machines can share one path; a final step encodes the video.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vdtm {

struct FrameSelection {
  int begin = 0;        // first frame (inclusive)
  int end = -1;         // last frame (exclusive); -1: all
  int shard_index = 0;  // this process renders frames with (frame - begin) % shard_count == index
  int shard_count = 1;

  bool Validate(int total_frames, std::string* why) const;
  // The selected frame numbers, ascending.
  std::vector<int> Frames(int total_frames) const;
  bool IsWholePath(int total_frames) const;
};

// "A:B" (B exclusive; either may be empty: ":B", "A:") -> begin/end. nullopt when malformed.
std::optional<std::pair<int, int>> ParseFrameRange(const std::string& text);
// "I/N" with 0 <= I < N. nullopt when malformed.
std::optional<std::pair<int, int>> ParseShard(const std::string& text);

// frames_dir/frame_00042.png (five digits, more when the path has more frames).
std::filesystem::path FramePath(const std::filesystem::path& frames_dir, int frame, int total_frames);
// The ffmpeg input pattern matching FramePath, e.g. frames_dir/frame_%05d.png.
std::string FramePattern(const std::filesystem::path& frames_dir, int total_frames);

// Removes frames_dir's frame files of a path of `total_frames` (after --overwrite replaced
// another render, whose frames must not join this one); throws InputError when one cannot go.
void RemoveFrames(const std::filesystem::path& frames_dir, int total_frames);

// A frame counts as done when its file exists and decodes in full, without a decoder complaint,
// to an image of this size. Frames are written atomically, so vdtm never leaves a half-written
// one, but a copy or a full disk elsewhere can; which render a frame belongs to is the
// manifest's business (video/frame_manifest.h).
bool FrameIsComplete(const std::filesystem::path& frame, int width, int height);

}  // namespace vdtm
