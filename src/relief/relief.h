// Relief the proxy lacks, from the photographs: model-based stereo (Debevec 1996, thesis ch. 7)
// refines a rough proxy into a mesh that carries the recesses, reliefs and mouldings the photos
// agree on, in the proxy's frame. The algorithm, stage by stage:
//
//   1. MakeStereoShells     the photos' cameras at each searched level, before any is decoded
//                           (stereo_view.h);
//   2. ReliefBand           how far off the proxy to search, from the data: the sparse points'
//                           log depth relative to the proxy where the photos observed them;
//   3. SelectNeighbours     per key photo, the photos that see its middle from a useful angle;
//   4. SubdivideForRelief   the proxy resampled at a few pixels of the photos (relief_subdivide.h);
//   5. SearchInBatches      per key photo, the proxy depth offset per pixel (depth_search.h) from
//                           grey pyramids loaded when needed, in batches within the memory budget
//                           (relief_batches.h); each depth map cast into votes per vertex and freed;
//   6. FuseHeights          a height per vertex where the photos' votes agree (relief_fusion.h);
//   7. SimplifyMesh         what stayed flat collapses back to few faces, within `simplify_pixels`
//                           of the photos (the bound of simplify/proxy_detail.h).
//
// The result is a plain proxy mesh: render, flyaround, eval and export-web take it with --mesh
// (or as PROJECT/proxy.ply), simplified and cached like any big mesh when it has more faces than
// ProxyDetailOptions::kAutoMinFaces.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "importers/project.h"
#include "relief/depth_search.h"
#include "relief/relief_fusion.h"

namespace vdtm {

struct ReliefOptions {
  int stereo_size = 1024;  // the finest searched level's larger side, at most (pixels)
  int levels = 2;          // pyramid levels searched, coarse to fine
  int neighbours = 4;      // photos compared with each key photo
  double band = 0.0;       // |ln(z / z_proxy)| searched; 0 = from the sparse points (ReliefBand)
  double edge_pixels = 2.0;    // resampled edge length, finest-level pixels where seen closest
  int max_segments = 512;      // per proxy edge
  double fill_pixels = 32.0;   // holes in the evidence close from their rim up to this far
                               // (finest-level pixels; relief_fusion.h)
  size_t max_faces = 4000000;  // of the resampled proxy (edges lengthen to stay within it, and
                               // within what memory_budget leaves beside photos and a search)
  double simplify_pixels = 0.25;  // error bound of the final simplification, photo pixels
  size_t memory_budget = 0;       // bytes; 0 = no limit (relief_batches.h)
  std::filesystem::path scratch_dir;  // where votes spill beyond the budget; empty = the system's
                                      // temporary folder
  DepthSearchOptions search;
  FusionOptions fusion;

  bool Validate(std::string* why) const;
};

struct ReliefReport {
  size_t photos = 0;
  double band = 0.0;
  bool band_from_points = false;
  size_t band_observations = 0;
  double stereo_scale = 1.0;          // finest searched level / photo, linear
  double confident_fraction = 0.0;    // of searched key pixels with an answer, all photos
  size_t proxy_faces = 0, grid_faces = 0, output_faces = 0;
  size_t vertices_seen = 0, vertices_answered = 0, vertices_moved = 0;
  double area_seen = 0.0, area_moved = 0.0;     // world units^2, of the resampled proxy
  double moved_median = 0.0, moved_p90 = 0.0, moved_max = 0.0;           // world units
  double moved_median_px = 0.0, moved_p90_px = 0.0, moved_max_px = 0.0;  // photo pixels
  double simplify_error = 0.0;        // world units
  size_t estimated_bytes = 0;         // what the largest batch was planned to hold at most
  size_t peak_bytes = 0;              // what the run held at most, as it accounts (ReliefMemory)
  size_t least_bytes = 0;             // the least budget it needs: one key photo and the mesh
  int concurrent_searches = 1;        // key photos a batch, at most (one search a thread at once)
  size_t batches = 0, pyramid_loads = 0;  // loads: photos + reloads
  size_t votes = 0, vote_bytes = 0, spilled_bytes = 0;
  double seconds_setup = 0.0, seconds_search = 0.0, seconds_load = 0.0, seconds_mesh = 0.0,
         seconds_total = 0.0;  // seconds_load: of seconds_search

  std::string Describe() const;  // several lines, for the command's summary
};

struct ReliefResult {
  TriangleMesh mesh;  // world coordinates, the proxy's frame
  ReliefReport report;
};

// Refines `project`'s proxy mesh from its photographs. Throws InputError when the project has no
// mesh, a photo cannot be read, or not even one key photo with its neighbours fits in
// `options.memory_budget` beside the mesh (naming --memory-budget); VDTM_CHECKs
// options.Validate(). The photo count does not bound what fits.
ReliefResult RefineProxyRelief(const Project& project, const ReliefOptions& options);

}  // namespace vdtm
