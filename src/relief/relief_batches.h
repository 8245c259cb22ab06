// Model-based stereo within a memory budget, for any number of photos (relief.h, stage 4): the key
// photos are searched in batches of at most one per thread, in an order that keeps key photos
// sharing neighbours together (KeyOrder). A photo's pyramid is loaded when a batch first needs
// it and dropped once no pending key photo does; between batches the pyramids still needed stay
// while the budget allows, those needed last going first (Belady's rule: the order is known), and
// a photo evicted that way is loaded again later (counted). Each key photo's depth map becomes
// votes in the VoteStore (relief_fusion.h, CastVotes) right after its batch, and is freed; the
// votes are spilled to disk when they would crowd the next batch out.
//
// What is held is accounted for (ReliefMemory): the process and the mesh (`fixed`), the
// pyramids, the photos being decoded, the searches, the depth maps and the votes in memory; the
// batch plan keeps the sum within the budget, and the peak is reported.
#pragma once

#include <atomic>
#include <cstddef>
#include <vector>

#include "importers/project.h"
#include "relief/relief_subdivide.h"
#include "relief/relief_votes.h"
#include "relief/depth_search.h"
#include "relief/relief_fusion.h"
#include "relief/stereo_view.h"

namespace vdtm {

struct ReliefOptions;

// Bytes held at once, as the run accounts for them, and the most at any time.
class ReliefMemory {
 public:
  void Add(size_t bytes);
  void Release(size_t bytes) { now_ -= bytes; }
  size_t Now() const { return now_; }
  size_t Peak() const { return peak_; }

 private:
  std::atomic<size_t> now_{0}, peak_{0};
};

// Key photos in search order: each next one the pending photo whose pyramids (its own and its
// neighbours') overlap most with the previous key's, the lowest index on ties.
std::vector<int> KeyOrder(const std::vector<std::vector<int>>& neighbours);

// Bytes one key photo's search holds at its finest level of `pixels`: three cost volumes
// (data, with the prior, aggregated) of the fine steps, each neighbour's cost map and the warp
// buffers; the coarser levels need less.
size_t SearchBytes(size_t pixels, const ReliefOptions& options);

struct StereoInputs {
  const Project& project;
  const LocalMesh& mesh;
  const LocalFrame& frame;
  const std::vector<StereoShell>& shells;
  const std::vector<std::vector<int>>& neighbours;  // per key photo (SelectNeighbours)
  double band = 0.0;
};

struct StereoOutputs {
  const ReliefGrid& grid;
  const std::vector<glm::vec3>& local_vertices;
  FusionEvidence* evidence;
  VoteStore* votes;
};

struct BatchReport {
  size_t searched = 0, confident = 0;  // pixels, all key photos
  size_t loads = 0;                    // pyramids loaded (photos + reloads)
  size_t batches = 0;
  int most_keys = 0;                   // key photos searched at once, at most
  size_t planned_bytes = 0;            // the most a batch plan allowed for, `fixed` included
  double seconds_load = 0.0;
};

// The least budget that searches `key`: `fixed`, its and its neighbours' pyramids, one photo
// decoded, its search, depth map and votes (for `vertices` at most).
size_t KeyPhotoBytes(const StereoInputs& in, int key, size_t vertices, size_t fixed, const ReliefOptions& options);

// Searches every key photo and casts its votes, within `budget` (0: none) of which `fixed` is
// already held (and accounted in `memory`). The budget must fit KeyPhotoBytes of every photo.
BatchReport SearchInBatches(const StereoInputs& in, const StereoOutputs& out, const ReliefOptions& options,
                            size_t budget, size_t fixed, ReliefMemory* memory);

}  // namespace vdtm
