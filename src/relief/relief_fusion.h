// Fusing the key photos' depth maps (depth_search.h) into a height per vertex of the resampled
// proxy (relief_subdivide.h), along the proxy's normal: "model only what the scene requires".
// Streaming: each depth map is cast into votes (CastVotes, relief_votes.h) as soon as it is found
// and freed; FuseHeights then reads only the votes.
//
// Vertex v (normal n) is seen by photo k when it projects into the frame in front of the camera
// and agrees with k's proxy depth map (so a photo does not vote for surface it cannot see).
// Photo k's answer s = ln(z / z_proxy) at v's pixel puts the surface at c_k + e^s (v - c_k); for
// a relief parallel to the proxy that is the height h_k = (e^s - 1) n . (v - c_k). Grazing views
// (|cos| below `min_cos`) do not vote. The height kept is the median of the largest set of
// answers that agree within `agreement_steps` depth steps of each photo, when that set has at
// least `min_views` photos and is at least half of the photos that answered (0 when that is
// within half the agreement of the proxy: the photos confirm it); otherwise the
// vertex has no answer. A vertex without an answer whose neighbours mostly have one takes their
// mean, ring by ring for `fill_passes` (a glossy pane inside a recess, a patch without texture);
// the rest stays on the proxy (h = 0). Fixed vertices stay. Two passes of a median over each
// vertex's neighbours then remove what one vertex alone claims (spikes, pits).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "relief/depth_search.h"
#include "relief/relief_subdivide.h"
#include "relief/relief_votes.h"
#include "relief/stereo_view.h"

namespace vdtm {

struct FusionOptions {
  int min_views = 2;
  double agreement_steps = 3.0;
  double min_cos = 0.3;
  int median_passes = 2;
  // Holes in the evidence close from their rim, one ring of vertices per pass (FillPass); the
  // driver sets it from a hole size in pixels (ReliefOptions::fill_pixels).
  int fill_passes = 0;
};

struct FusedHeights {
  std::vector<double> height;       // per vertex, world units along ReliefGrid::normal
  std::vector<double> footprint;    // per vertex: world size of a finest-level pixel, the
                                    // smallest over the photos that see it (+inf: none does)
  size_t seen = 0;                  // vertices some photo sees
  size_t answered = 0;              // of those, vertices some photo answered for
};

// What the photos' proxy depth tests say per vertex, gathered key photo by key photo.
struct FusionEvidence {
  explicit FusionEvidence(size_t vertices);
  std::vector<double> footprint;  // world size of a finest-level pixel, the smallest so far
  std::vector<uint8_t> seen;      // 1 where some photo sees the vertex
};

// Photo `photo`'s votes from its finest level `level` and its answer `map` (no answer where
// map.offset is empty: it still sees) into `store`, and what it sees into `evidence`. Fusion
// needs nothing else of the photo, so its depth map can go. `local_vertices` are the grid's
// vertices in the views' local frame. Parallel over the vertices.
void CastVotes(const ReliefGrid& grid, const std::vector<glm::vec3>& local_vertices, const StereoLevel& level,
               const ReliefDepthMap& map, uint32_t photo, const FusionOptions& options, FusionEvidence* evidence,
               VoteStore* store);

// The heights from every photo's votes; `centres[k]` is photo k's camera centre (local frame).
FusedHeights FuseHeights(const ReliefGrid& grid, const std::vector<glm::vec3>& local_vertices,
                         const std::vector<glm::vec3>& centres, const VoteStore& store, FusionEvidence evidence,
                         const FusionOptions& options);

}  // namespace vdtm
