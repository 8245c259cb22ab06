// Prepared sources on disk (issue 13, "prepared once"): one file per source, named by a key over
// everything that determines its content, so a re-run, `vdtm eval` and every `flyaround --shard`
// on a shared filesystem read what one process prepared instead of preparing again.
//
// Why our own files and not OpenImageIO's tiled, mip-mapped textures (maketx) behind its
// ImageCache/TextureSystem: a prepared source is more than a photo (the feather in alpha, the
// proxy's depth map and face ids at several levels), it is read whole per level (a frame loads
// the levels it samples once, then the inner loop reads plain arrays), and the inner loop's cost
// per lookup is a few nanoseconds: ImageCache's per-lookup tile lookup and locking would cost
// more than the blend itself (measured in docs/scale.md). So levels are stored as raw arrays
// with a checksum each, read with one pread per level.
//
// File layout (little-endian): "VDTMSRC1", u32 version, u32 colour levels C, u32 depth levels D,
// u32 bytes per face id (2 or 4), the 16-byte key; then C + D entries {i32 width, i32 height,
// u64 offset, u64 XXH3-64 of the level's bytes}; then the levels: colour as RGBA8 rows, depth as
// face-id rows.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "render/source_view.h"

namespace vdtm {

// XXH3-128 of a source's inputs.
struct SourceKey {
  uint64_t high = 0, low = 0;
  std::string Hex() const;  // 32 lowercase hex digits
  bool operator==(const SourceKey& o) const { return high == o.high && low == o.low; }
};

// Streams the inputs of a key.
class SourceKeyHasher {
 public:
  SourceKeyHasher();
  ~SourceKeyHasher();
  SourceKeyHasher(const SourceKeyHasher&) = delete;
  SourceKeyHasher& operator=(const SourceKeyHasher&) = delete;

  void Add(const void* data, size_t bytes);
  template <typename T>
  void AddValue(const T& value) {
    Add(&value, sizeof(value));
  }
  void AddString(const std::string& text);
  // The file's bytes and size; throws InputError naming the file when it cannot be read.
  void AddFile(const std::filesystem::path& path);
  SourceKey Finish() const;

 private:
  void* state_;
};

// "<dir>/<key>.vdtmsrc".
std::filesystem::path SourceCachePath(const std::filesystem::path& dir, const SourceKey& key);

// Writes every level of `view` (all resident) to `path` atomically (temporary file, fsync-free
// rename). Throws InputError naming the file, with the OS's reason, when a write fails.
void WriteSourceFile(const std::filesystem::path& path, const SourceKey& key, const SourceView& view);

// Reads the level table of `path` and its coarsest depth level into `view`, whose name and
// camera the caller has set; every other level is left not resident (first_resident = colour
// levels). Returns false, with the reason, for a missing file, another version or key, a
// truncated file or a shape that disagrees with the camera: the caller prepares it again.
// Sets the file's access time (PruneCache removes the least recently used entries first).
bool ReadSourceShell(const std::filesystem::path& path, const SourceKey& key, SourceView* view,
                     std::string* why);

// Makes colour levels >= `level` and the depth levels they need resident, reading the missing
// ones from `path` and verifying their checksums, once per version of the file (device, inode,
// modification time) and level in this process: an evicted source loaded again is not hashed
// again. Throws InputError naming the file and the level on a short read or a checksum mismatch.
void ReadSourceLevels(const std::filesystem::path& path, int level, SourceView* view);

// Levels ReadSourceLevels has hashed in this process (for tests and benchmarks).
size_t SourceLevelsHashed();

}  // namespace vdtm
