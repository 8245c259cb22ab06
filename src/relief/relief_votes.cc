#include "relief/relief_votes.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <cstring>
#include <string>
#include <utility>

#include "core/error.h"

namespace vdtm {
namespace {

std::string SpillError(const char* what) {
  return std::string(what) + " the temporary file of the stereo votes (spilled to stay within --memory-budget): " +
         std::strerror(errno);
}

}  // namespace

VoteStore::VoteStore(size_t vertices, size_t photos, std::filesystem::path spill_folder)
    : vertices_(vertices), logs_(photos), folder_(std::move(spill_folder)) {}

VoteStore::~VoteStore() {
  if (fd_ >= 0) ::close(fd_);
}

void VoteStore::Add(uint32_t photo, double step, std::vector<VertexVote> votes) {
  Log& log = logs_[photo];
  log.step = step;
  log.chunk_begin.assign(Chunks() + 1, 0);
  size_t v = 0;
  for (size_t c = 0; c <= Chunks(); ++c) {
    const size_t first_vertex = c * kChunkVertices;
    while (v < votes.size() && votes[v].vertex < first_vertex) ++v;
    log.chunk_begin[c] = static_cast<uint32_t>(v);
  }
  log.chunk_begin.back() = static_cast<uint32_t>(votes.size());
  votes.shrink_to_fit();
  votes_ += votes.size();
  resident_bytes_ += votes.size() * sizeof(VertexVote);
  log.votes = std::move(votes);
  order_.push_back(photo);
}

void VoteStore::SpillDownTo(size_t bytes) {
  while (resident_bytes_ > bytes && spilled_logs_ < order_.size()) {
    Log& log = logs_[order_[spilled_logs_++]];
    if (fd_ < 0) {
      std::string name = (folder_ / "vdtm-relief-votes-XXXXXX").string();
      fd_ = ::mkstemp(name.data());
      if (fd_ < 0) throw InputError(folder_.string(), SpillError("cannot create"));
      ::unlink(name.c_str());
    }
    const size_t size = log.votes.size() * sizeof(VertexVote);
    log.file_offset = static_cast<int64_t>(spilled_bytes_);
    const char* p = reinterpret_cast<const char*>(log.votes.data());
    for (size_t done = 0; done < size;) {
      const ssize_t wrote = ::pwrite(fd_, p + done, size - done, static_cast<off_t>(spilled_bytes_ + done));
      if (wrote <= 0) throw InputError(folder_.string(), SpillError("cannot write"));
      done += static_cast<size_t>(wrote);
    }
    spilled_bytes_ += size;
    resident_bytes_ -= size;
    std::vector<VertexVote>().swap(log.votes);
  }
}

void VoteStore::ReadLog(const Log& log, size_t chunk, std::vector<VertexVote>* out) const {
  const size_t first = log.chunk_begin[chunk], count = log.chunk_begin[chunk + 1] - first;
  out->resize(count);
  char* p = reinterpret_cast<char*>(out->data());
  const size_t size = count * sizeof(VertexVote);
  const size_t offset = static_cast<size_t>(log.file_offset) + first * sizeof(VertexVote);
  for (size_t done = 0; done < size;) {
    const ssize_t got = ::pread(fd_, p + done, size - done, static_cast<off_t>(offset + done));
    if (got <= 0) throw InputError(folder_.string(), SpillError("cannot read back"));
    done += static_cast<size_t>(got);
  }
}

void VoteStore::ReadChunk(size_t chunk, std::vector<uint32_t>* begin, std::vector<PhotoVote>* votes) const {
  const size_t first_vertex = chunk * kChunkVertices;
  const size_t count = std::min<size_t>(kChunkVertices, vertices_ - first_vertex);
  begin->assign(count + 1, 0);
  size_t total = 0;
  for (const Log& log : logs_) {
    if (log.chunk_begin.empty()) continue;
    total += log.chunk_begin[chunk + 1] - log.chunk_begin[chunk];
  }
  votes->resize(total);
  // Counting sort by vertex; photos in index order keep each vertex's votes in photo order. A
  // log in memory is read where it is; a spilled one is read back from the file.
  struct Range {
    uint32_t photo;
    const VertexVote* begin;
    const VertexVote* end;
  };
  std::vector<Range> ranges;
  std::vector<std::vector<VertexVote>> read_back;  // their buffers stay put as it grows
  for (uint32_t photo = 0; photo < logs_.size(); ++photo) {
    const Log& log = logs_[photo];
    if (log.chunk_begin.empty()) continue;
    const size_t first = log.chunk_begin[chunk], n = log.chunk_begin[chunk + 1] - first;
    const VertexVote* at = nullptr;
    if (log.file_offset < 0) {
      at = log.votes.data() + first;
    } else {
      read_back.emplace_back();
      ReadLog(log, chunk, &read_back.back());
      at = read_back.back().data();
    }
    for (const VertexVote* v = at; v != at + n; ++v) ++(*begin)[v->vertex - first_vertex + 1];
    ranges.push_back({photo, at, at + n});
  }
  for (size_t i = 0; i < count; ++i) (*begin)[i + 1] += (*begin)[i];
  std::vector<uint32_t> next(begin->begin(), begin->end() - 1);
  for (const Range& r : ranges) {
    for (const VertexVote* v = r.begin; v != r.end; ++v) (*votes)[next[v->vertex - first_vertex]++] = PhotoVote{r.photo, v->s};
  }
}

}  // namespace vdtm
