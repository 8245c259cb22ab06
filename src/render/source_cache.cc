#include "render/source_cache.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <tuple>
#include <vector>

#include <xxhash.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"

namespace vdtm {
namespace {

// The levels this process has verified, by file version (device, inode, modification time) and
// level: under a budget smaller than a fly-around's sources, a photo is evicted and loaded
// again many times, and hashing its levels at every load cost as much as reading them. A file
// replaced (a new inode) or written in place (a new time) is verified again.
using VerifiedLevel = std::tuple<dev_t, ino_t, int64_t, int64_t, int>;
std::mutex verified_mutex;
std::set<VerifiedLevel> verified_levels;
size_t levels_hashed = 0;

// Whether level `index` (colour levels, then depth) of the open file needs its checksum computed.
// Counts it as hashed when it does; `Verified` records it once the checksum matched.
class LevelVerifier {
 public:
  explicit LevelVerifier(int fd) {
    struct stat st {};
    known_ = ::fstat(fd, &st) == 0;
    dev_ = st.st_dev;
    ino_ = st.st_ino;
    sec_ = st.st_mtim.tv_sec;
    nsec_ = st.st_mtim.tv_nsec;
  }
  bool NeedsHash(int index) const {
    std::lock_guard<std::mutex> lock(verified_mutex);
    if (known_ && verified_levels.count({dev_, ino_, sec_, nsec_, index}) > 0) return false;
    ++levels_hashed;
    return true;
  }
  void Verified(int index) const {
    if (!known_) return;
    std::lock_guard<std::mutex> lock(verified_mutex);
    verified_levels.insert({dev_, ino_, sec_, nsec_, index});
  }

 private:
  bool known_ = false;
  dev_t dev_{};
  ino_t ino_{};
  int64_t sec_ = 0, nsec_ = 0;
};

constexpr char kMagic[8] = {'V', 'D', 'T', 'M', 'S', 'R', 'C', '1'};
// 2: colour levels in either TexelFormat (the header's texel_bytes).
constexpr uint32_t kVersion = 2;

struct LevelEntry {
  int32_t width = 0, height = 0;
  uint64_t offset = 0, checksum = 0;
};

struct Header {
  char magic[8];
  uint32_t version, color_levels, depth_levels;
  uint16_t face_id_bytes, texel_bytes;  // texel_bytes: TexelBytes of the colour's TexelFormat
  uint64_t key_high, key_low;
};
static_assert(sizeof(Header) == 40, "packed header");
static_assert(sizeof(LevelEntry) == 24, "packed level entry");

size_t ColorBytes(int w, int h, uint32_t texel_bytes) { return texel_bytes * static_cast<size_t>(w) * h; }
TexelFormat FormatOf(uint32_t texel_bytes) {
  return texel_bytes == TexelBytes(TexelFormat::kHalf) ? TexelFormat::kHalf : TexelFormat::kSrgb8;
}
size_t DepthBytes(int w, int h, uint32_t id_bytes) { return id_bytes * static_cast<size_t>(w) * h; }

uint64_t Checksum(const void* a, size_t a_bytes, const void* b = nullptr, size_t b_bytes = 0) {
  XXH3_state_t* state = XXH3_createState();
  XXH3_64bits_reset(state);
  XXH3_64bits_update(state, a, a_bytes);
  if (b != nullptr) XXH3_64bits_update(state, b, b_bytes);
  const uint64_t h = XXH3_64bits_digest(state);
  XXH3_freeState(state);
  return h;
}

class File {
 public:
  explicit File(const std::filesystem::path& path) : fd_(::open(path.c_str(), O_RDONLY | O_CLOEXEC)) {}
  ~File() {
    if (fd_ >= 0) ::close(fd_);
  }
  bool ok() const { return fd_ >= 0; }
  // Reads exactly `bytes` at `offset`; false on a short read or an error.
  bool ReadAt(void* out, size_t bytes, uint64_t offset) const {
    char* p = static_cast<char*>(out);
    while (bytes > 0) {
      const ssize_t got = ::pread(fd_, p, bytes, static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) return false;
      p += got;
      bytes -= static_cast<size_t>(got);
      offset += static_cast<uint64_t>(got);
    }
    return true;
  }
  int fd() const { return fd_; }
  uint64_t Size() const {
    const off_t end = ::lseek(fd_, 0, SEEK_END);
    return end < 0 ? 0 : static_cast<uint64_t>(end);
  }

 private:
  int fd_;
};

}  // namespace

std::string SourceKey::Hex() const {
  return Format("%016llx%016llx", static_cast<unsigned long long>(high),
                static_cast<unsigned long long>(low));
}

SourceKeyHasher::SourceKeyHasher() : state_(XXH3_createState()) {
  XXH3_128bits_reset(static_cast<XXH3_state_t*>(state_));
  AddValue(kVersion);
}

SourceKeyHasher::~SourceKeyHasher() { XXH3_freeState(static_cast<XXH3_state_t*>(state_)); }

void SourceKeyHasher::Add(const void* data, size_t bytes) {
  XXH3_128bits_update(static_cast<XXH3_state_t*>(state_), data, bytes);
}

void SourceKeyHasher::AddString(const std::string& text) {
  AddValue(static_cast<uint64_t>(text.size()));
  Add(text.data(), text.size());
}

void SourceKeyHasher::AddFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), std::string("cannot read: ") + std::strerror(errno));
  std::vector<char> buffer(1 << 20);
  uint64_t total = 0;
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const std::streamsize got = in.gcount();
    if (got > 0) {
      Add(buffer.data(), static_cast<size_t>(got));
      total += static_cast<uint64_t>(got);
    }
  }
  if (in.bad()) throw InputError(path.string(), std::string("read failed: ") + std::strerror(errno));
  AddValue(total);
}

SourceKey SourceKeyHasher::Finish() const {
  const XXH128_hash_t h = XXH3_128bits_digest(static_cast<XXH3_state_t*>(state_));
  return SourceKey{h.high64, h.low64};
}

std::filesystem::path SourceCachePath(const std::filesystem::path& dir, const SourceKey& key) {
  return dir / (key.Hex() + ".vdtmsrc");
}

void WriteSourceFile(const std::filesystem::path& path, const SourceKey& key, const SourceView& view) {
  VDTM_CHECK(view.first_resident == 0);
  const int c = view.color_levels(), d = view.depth_levels();
  Header header{};
  std::memcpy(header.magic, kMagic, sizeof(kMagic));
  header.version = kVersion;
  header.color_levels = static_cast<uint32_t>(c);
  header.depth_levels = static_cast<uint32_t>(d);
  header.face_id_bytes = view.short_face_ids ? 2 : 4;
  header.texel_bytes = static_cast<uint16_t>(TexelBytes(view.color[0].format));
  header.key_high = key.high;
  header.key_low = key.low;
  std::vector<LevelEntry> entries(c + d);
  uint64_t offset = sizeof(Header) + sizeof(LevelEntry) * entries.size();
  for (int l = 0; l < c; ++l) {
    const TexelLevel& t = view.color[l];
    VDTM_CHECK(t.format == view.color[0].format);
    entries[l] = {t.width, t.height, offset, Checksum(t.bytes(), t.byte_count())};
    offset += t.byte_count();
  }
  const auto ids = [&](const DepthLevel& z) -> const void* {
    return view.short_face_ids ? static_cast<const void*>(z.data16()) : z.data32();
  };
  for (int l = 0; l < d; ++l) {
    const DepthLevel& z = view.depth[l];
    const size_t bytes = DepthBytes(z.width, z.height, header.face_id_bytes);
    entries[c + l] = {z.width, z.height, offset, Checksum(ids(z), bytes)};
    offset += bytes;
  }
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(&header), sizeof(header));
    out.write(reinterpret_cast<const char*>(entries.data()),
              static_cast<std::streamsize>(sizeof(LevelEntry) * entries.size()));
    for (const TexelLevel& t : view.color) {
      out.write(static_cast<const char*>(t.bytes()), static_cast<std::streamsize>(t.byte_count()));
    }
    for (const DepthLevel& z : view.depth) {
      out.write(static_cast<const char*>(ids(z)),
                static_cast<std::streamsize>(DepthBytes(z.width, z.height, header.face_id_bytes)));
    }
  });
}

namespace {

bool ReadTable(const File& file, const SourceKey& key, Header* header, std::vector<LevelEntry>* entries,
               std::string* why) {
  if (!file.ok()) {
    *why = "not in the cache";
    return false;
  }
  if (!file.ReadAt(header, sizeof(*header), 0) || std::memcmp(header->magic, kMagic, 8) != 0) {
    *why = "not a prepared-source file";
    return false;
  }
  if (header->version != kVersion) {
    *why = "prepared by another version (" + std::to_string(header->version) + ")";
    return false;
  }
  if (header->key_high != key.high || header->key_low != key.low) {
    *why = "key mismatch";
    return false;
  }
  if (header->color_levels < 1 || header->color_levels > 32 || header->depth_levels < 1 ||
      header->depth_levels > 32 || (header->face_id_bytes != 2 && header->face_id_bytes != 4)) {
    *why = "bad level count";
    return false;
  }
  if (header->texel_bytes != TexelBytes(TexelFormat::kSrgb8) &&
      header->texel_bytes != TexelBytes(TexelFormat::kHalf)) {
    *why = "unknown texel size " + std::to_string(header->texel_bytes) + " (expected 4 or 8 bytes)";
    return false;
  }
  entries->resize(header->color_levels + header->depth_levels);
  if (!file.ReadAt(entries->data(), sizeof(LevelEntry) * entries->size(), sizeof(Header))) {
    *why = "truncated level table";
    return false;
  }
  const uint64_t size = file.Size();
  for (size_t i = 0; i < entries->size(); ++i) {
    const LevelEntry& e = (*entries)[i];
    const bool color = i < header->color_levels;
    if (e.width < 1 || e.height < 1 || e.width > (1 << 20) || e.height > (1 << 20)) {
      *why = "bad level size";
      return false;
    }
    const uint64_t bytes =
        color ? ColorBytes(e.width, e.height, header->texel_bytes) : DepthBytes(e.width, e.height, header->face_id_bytes);
    if (e.offset > size || bytes > size - e.offset) {
      *why = "truncated (level " + std::to_string(i) + " ends past the file's " +
             std::to_string(size) + " bytes)";
      return false;
    }
  }
  return true;
}

void ReadDepthLevel(const File& file, const std::filesystem::path& path, const LevelEntry& e,
                    uint32_t id_bytes, int level, DepthLevel* z) {
  const size_t n = static_cast<size_t>(e.width) * e.height;
  z->width = e.width;
  z->height = e.height;
  void* data = nullptr;
  if (id_bytes == 2) {
    z->face16.resize(n);
    data = z->face16.data();
  } else {
    z->face32.resize(n);
    data = z->face32.data();
  }
  if (!file.ReadAt(data, n * id_bytes, e.offset)) {
    throw InputError(path.string(), "short read of depth level " + std::to_string(level));
  }
  if (Checksum(data, n * id_bytes) != e.checksum) {
    throw InputError(path.string(), "checksum mismatch in depth level " + std::to_string(level) +
                                        " (a damaged cache entry: delete it to prepare again)");
  }
}

}  // namespace

bool ReadSourceShell(const std::filesystem::path& path, const SourceKey& key, SourceView* view,
                     std::string* why) {
  const File file(path);
  Header header{};
  std::vector<LevelEntry> entries;
  if (!ReadTable(file, key, &header, &entries, why)) return false;
  const int c = static_cast<int>(header.color_levels), d = static_cast<int>(header.depth_levels);
  if (entries[0].width != view->width() || entries[0].height != view->height()) {
    *why = "prepared at another size";
    return false;
  }
  if ((header.face_id_bytes == 2) != view->short_face_ids) {
    *why = "prepared for a proxy of another face count";
    return false;
  }
  view->color.assign(c, TexelLevel{});
  view->depth.assign(d, DepthLevel{});
  for (int l = 0; l < c; ++l) {
    view->color[l].width = entries[l].width;
    view->color[l].height = entries[l].height;
    view->color[l].format = FormatOf(header.texel_bytes);
  }
  for (int l = 0; l < d; ++l) {
    view->depth[l].width = entries[c + l].width;
    view->depth[l].height = entries[c + l].height;
  }
  try {
    ReadDepthLevel(file, path, entries[c + d - 1], header.face_id_bytes, d - 1, &view->depth[d - 1]);
  } catch (const InputError& e) {
    *why = e.what();
    return false;
  }
  view->first_resident = c;
  // Used now: the access time orders PruneCache's removals (set explicitly, whatever the mount's
  // atime policy; the modification time, part of a level's verified identity, is left alone).
  const struct timespec times[2] = {{0, UTIME_NOW}, {0, UTIME_OMIT}};
  ::futimens(file.fd(), times);
  return true;
}

namespace {

// [begin, end) of `file` mapped read-only, populated up front (one call instead of a page fault
// per 4 KiB, which dominated loading on this project's VM), kept by `view` until eviction.
const char* MapRange(const File& file, const std::filesystem::path& path, uint64_t begin,
                     uint64_t end, SourceView* view) {
  const uint64_t page = static_cast<uint64_t>(::sysconf(_SC_PAGE_SIZE));
  const uint64_t start = begin / page * page;
  auto mapping = std::make_shared<FileMapping>();
  void* base = ::mmap(nullptr, end - start, PROT_READ, MAP_PRIVATE | MAP_POPULATE, file.fd(),
                      static_cast<off_t>(start));
  if (base == MAP_FAILED) {
    throw InputError(path.string(), std::string("cannot map: ") + std::strerror(errno));
  }
  mapping->base = base;
  mapping->length = end - start;
  view->mappings.push_back(mapping);
  return static_cast<const char*>(base) + (begin - start);
}

// What mapping one file's levels reads: the file, its header and level table, the verifier.
struct LevelFile {
  const File& file;
  const std::filesystem::path& path;
  const Header& header;
  const std::vector<LevelEntry>& entries;
  const LevelVerifier& verifier;
};

// Colour levels [level, view->first_resident) mapped in one range, each checked against its
// checksum unless this file version's level was verified before.
void MapColourLevels(const LevelFile& in, int level, SourceView* view) {
  const std::vector<LevelEntry>& entries = in.entries;
  const int last = view->first_resident - 1;
  const uint64_t begin = entries[level].offset;
  const uint32_t texel_bytes = in.header.texel_bytes;
  const char* bytes = MapRange(in.file, in.path, begin,
                               entries[last].offset + ColorBytes(entries[last].width, entries[last].height, texel_bytes),
                               view);
  for (int l = level; l <= last; ++l) {
    const LevelEntry& e = entries[l];
    TexelLevel& t = view->color[l];
    if (FormatOf(texel_bytes) != t.format) throw InputError(in.path.string(), "changed since it was opened");
    if (t.format == TexelFormat::kHalf) {
      t.mapped_wide = reinterpret_cast<const RgbaHalf*>(bytes + (e.offset - begin));
    } else {
      t.mapped = reinterpret_cast<const Rgba8*>(bytes + (e.offset - begin));
    }
    if (in.verifier.NeedsHash(l)) {
      if (Checksum(t.bytes(), ColorBytes(e.width, e.height, texel_bytes)) != e.checksum) {
        t.mapped = nullptr;
        t.mapped_wide = nullptr;
        throw InputError(in.path.string(), "checksum mismatch in colour level " + std::to_string(l) +
                                               " (a damaged cache entry: delete it to prepare again)");
      }
      in.verifier.Verified(l);
    }
  }
}

// Depth levels [first, end) mapped in one range, checked as the colour levels are.
void MapDepthLevels(const LevelFile& in, int first, int end, SourceView* view) {
  const int c = view->color_levels();
  const uint32_t id_bytes = in.header.face_id_bytes;
  const LevelEntry& last = in.entries[c + end - 1];
  const uint64_t begin = in.entries[c + first].offset;
  const char* bytes = MapRange(in.file, in.path, begin, last.offset + DepthBytes(last.width, last.height, id_bytes), view);
  for (int l = first; l < end; ++l) {
    const LevelEntry& e = in.entries[c + l];
    DepthLevel& z = view->depth[l];
    const char* at = bytes + (e.offset - begin);
    if (in.verifier.NeedsHash(c + l)) {
      if (Checksum(at, DepthBytes(e.width, e.height, id_bytes)) != e.checksum) {
        throw InputError(in.path.string(), "checksum mismatch in depth level " + std::to_string(l) +
                                               " (a damaged cache entry: delete it to prepare again)");
      }
      in.verifier.Verified(c + l);
    }
    if (id_bytes == 2) {
      z.mapped16 = reinterpret_cast<const uint16_t*>(at);
    } else {
      z.mapped32 = reinterpret_cast<const int32_t*>(at);
    }
  }
}

}  // namespace

void ReadSourceLevels(const std::filesystem::path& path, int level, SourceView* view) {
  if (level >= view->first_resident) return;
  const File file(path);
  Header header{};
  std::vector<LevelEntry> entries;
  std::string why;
  // The key was checked when the shell was read; here only the table's shape matters.
  if (!file.ok()) throw InputError(path.string(), std::string("cannot open: ") + std::strerror(errno));
  if (!file.ReadAt(&header, sizeof(header), 0)) throw InputError(path.string(), "short read of header");
  const SourceKey key{header.key_high, header.key_low};
  if (!ReadTable(file, key, &header, &entries, &why)) throw InputError(path.string(), why);
  const LevelVerifier verifier(file.fd());
  if (static_cast<int>(header.color_levels) != view->color_levels() ||
      static_cast<int>(header.depth_levels) != view->depth_levels()) {
    throw InputError(path.string(), "changed since it was opened");
  }
  // The missing levels are contiguous in the file (colour levels in order, then depth levels):
  // one read-only mapping per kind.
  const LevelFile in{file, path, header, entries, verifier};
  MapColourLevels(in, level, view);
  const int first_depth = view->DepthLevelFor(level);
  const int resident_depth = view->DepthLevelFor(view->first_resident);
  if (first_depth < resident_depth) MapDepthLevels(in, first_depth, resident_depth, view);
  view->first_resident = level;
}

size_t SourceLevelsHashed() {
  std::lock_guard<std::mutex> lock(verified_mutex);
  return levels_hashed;
}

}  // namespace vdtm
