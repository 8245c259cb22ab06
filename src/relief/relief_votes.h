// The key photos' answers as fusion reads them (relief_fusion.h), kept compactly so that no depth
// map outlives its key photo's search: per photo, the vertices it answered for and its answer
// s = ln(z / z_proxy) there (8 bytes a vote, against 4 bytes a pixel for the depth map), in vertex
// order. Fusion reads them a chunk of vertices at a time, each vertex's votes in photo order (the
// order of the fusion rule's tie-break).
//
// Within a memory budget the store writes its oldest logs to a temporary file (SpillDownTo) and
// reads them back chunk by chunk: the votes are bounded by the disk, not the budget. The file is
// unlinked as soon as it is created, so that nothing is left behind, whatever happens.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace vdtm {

struct VertexVote {
  uint32_t vertex;
  float s;  // ln(z / z_proxy) of the photo's answer at the vertex's pixel
};

struct PhotoVote {
  uint32_t photo;
  float s;
};

class VoteStore {
 public:
  // Vertices are read back in chunks of this many.
  static constexpr uint32_t kChunkVertices = 1u << 16;

  // `spill_folder`: where the temporary file goes when votes are spilled (created then).
  VoteStore(size_t vertices, size_t photos, std::filesystem::path spill_folder);
  ~VoteStore();
  VoteStore(const VoteStore&) = delete;
  VoteStore& operator=(const VoteStore&) = delete;

  // Photo `photo`'s votes, sorted by vertex, and the spacing of its finest hypotheses. Once per
  // photo; not thread-safe.
  void Add(uint32_t photo, double step, std::vector<VertexVote> votes);
  // Writes logs held in memory to the file, oldest first, until at most `bytes` stay resident.
  // Throws InputError naming the folder when the file cannot be created or written.
  void SpillDownTo(size_t bytes);

  size_t ResidentBytes() const { return resident_bytes_; }
  size_t SpilledBytes() const { return spilled_bytes_; }
  size_t Votes() const { return votes_; }
  double Step(uint32_t photo) const { return logs_[photo].step; }

  size_t Chunks() const { return (vertices_ + kChunkVertices - 1) / kChunkVertices; }
  // Chunk `chunk`'s votes, vertex by vertex (vertex chunk * kChunkVertices + i has
  // votes[begin[i], begin[i + 1])), each vertex's in photo order.
  void ReadChunk(size_t chunk, std::vector<uint32_t>* begin, std::vector<PhotoVote>* votes) const;

 private:
  struct Log {
    std::vector<VertexVote> votes;      // empty once spilled
    std::vector<uint32_t> chunk_begin;  // index of each chunk's first vote, and the count at the end
    int64_t file_offset = -1;           // bytes into the file once spilled
    double step = 0.0;
  };
  // A spilled log's votes of chunk `chunk`, read back from the file.
  void ReadLog(const Log& log, size_t chunk, std::vector<VertexVote>* out) const;

  size_t vertices_;
  std::vector<Log> logs_;
  std::vector<uint32_t> order_;  // photos in the order they were added
  size_t spilled_logs_ = 0;      // of order_
  std::filesystem::path folder_;
  int fd_ = -1;
  size_t resident_bytes_ = 0, spilled_bytes_ = 0, votes_ = 0;
};

}  // namespace vdtm
