#include "video/frame_plan.h"

#include <charconv>
#include <cstdio>

#include "core/error.h"
#include "core/format.h"
#include "importers/image_io.h"

namespace vdtm {
namespace {

std::optional<int> ParseInt(std::string_view text) {
  int value = 0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || ptr != text.data() + text.size()) return std::nullopt;
  return value;
}

int Digits(int total_frames) {
  int digits = 1;
  for (int n = std::max(total_frames - 1, 1); n >= 10; n /= 10) ++digits;
  return std::max(digits, 5);
}

}  // namespace

bool FrameSelection::Validate(int total_frames, std::string* why) const {
  const int last = end < 0 ? total_frames : end;
  if (begin < 0 || begin >= total_frames || last > total_frames || last <= begin) {
    *why = "frame range " + std::to_string(begin) + ":" + std::to_string(last) +
           " is not inside 0:" + std::to_string(total_frames);
    return false;
  }
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count) {
    *why = "shard " + std::to_string(shard_index) + "/" + std::to_string(shard_count) +
           " must satisfy 0 <= I < N";
    return false;
  }
  return true;
}

std::vector<int> FrameSelection::Frames(int total_frames) const {
  const int last = end < 0 ? total_frames : std::min(end, total_frames);
  std::vector<int> frames;
  for (int frame = begin; frame < last; ++frame) {
    if ((frame - begin) % shard_count == shard_index) frames.push_back(frame);
  }
  return frames;
}

bool FrameSelection::IsWholePath(int total_frames) const {
  return begin == 0 && (end < 0 || end >= total_frames) && shard_count == 1;
}

std::optional<std::pair<int, int>> ParseFrameRange(const std::string& text) {
  const size_t colon = text.find(':');
  if (colon == std::string::npos) return std::nullopt;
  const std::string_view a(text.data(), colon);
  const std::string_view b(text.data() + colon + 1, text.size() - colon - 1);
  std::pair<int, int> range{0, -1};
  if (!a.empty()) {
    const auto value = ParseInt(a);
    if (!value) return std::nullopt;
    range.first = *value;
  }
  if (!b.empty()) {
    const auto value = ParseInt(b);
    if (!value) return std::nullopt;
    range.second = *value;
  }
  return range;
}

std::optional<std::pair<int, int>> ParseShard(const std::string& text) {
  const size_t slash = text.find('/');
  if (slash == std::string::npos) return std::nullopt;
  const auto index = ParseInt(std::string_view(text.data(), slash));
  const auto count = ParseInt(std::string_view(text.data() + slash + 1, text.size() - slash - 1));
  if (!index || !count || *count < 1 || *index < 0 || *index >= *count) return std::nullopt;
  return std::make_pair(*index, *count);
}

std::filesystem::path FramePath(const std::filesystem::path& frames_dir, int frame, int total_frames) {
  return frames_dir / Format("frame_%0*d.png", Digits(total_frames), frame);
}

std::string FramePattern(const std::filesystem::path& frames_dir, int total_frames) {
  return (frames_dir / ("frame_%0" + std::to_string(Digits(total_frames)) + "d.png")).string();
}

void RemoveFrames(const std::filesystem::path& frames_dir, int total_frames) {
  for (int frame = 0; frame < total_frames; ++frame) {
    const std::filesystem::path path = FramePath(frames_dir, frame, total_frames);
    std::error_code error;
    std::filesystem::remove(path, error);
    if (error) throw InputError(path.string(), "cannot remove a frame of another render: " + error.message());
  }
}

bool FrameIsComplete(const std::filesystem::path& frame, int width, int height) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(frame, error)) return false;
  try {
    // Decoded in full: a truncated frame has a good header.
    const FloatImage image = ReadImageLinear(frame);
    return image.width == width && image.height == height;
  } catch (const InputError&) {
    return false;
  }
}

}  // namespace vdtm
