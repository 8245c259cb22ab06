#include "relief/relief.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/error.h"
#include "core/format.h"
#include "core/memory_budget.h"
#include "core/quantile.h"
#include "core/stopwatch.h"
#include "relief/relief_batches.h"
#include "relief/relief_setup.h"
#include "relief/relief_subdivide.h"
#include "relief/stereo_view.h"
#include "render/rasterizer.h"
#include "simplify/mesh_simplify.h"

namespace vdtm {
namespace {

// Grid and fusion bytes per resampled face: the mesh (faces, vertices, normals, heights, rings)
// and meshoptimizer's working set.
constexpr size_t kBytesPerGridFace = 160;
// The process itself (code of vdtm and its libraries, thread stacks, the allocator's slack):
// 25-30 MB resident measured, rounded up.
constexpr size_t kProcessBytes = size_t{48} << 20;

// The resampling targets: `edge_pixels` finest-level pixels where each face is seen closest,
// lengthened until the grid fits in `max_faces` (or is the proxy itself).
std::vector<double> GridTargets(const TriangleMesh& proxy, const std::vector<double>& footprint,
                                const ReliefOptions& options, size_t max_faces) {
  std::vector<double> target(footprint.size());
  for (double scale = 1.0;; scale *= 1.25) {
    for (size_t f = 0; f < footprint.size(); ++f) target[f] = options.edge_pixels * scale * footprint[f];
    const size_t faces = ReliefGridFaces(proxy, target, options.max_segments);
    if (faces <= max_faces || faces <= proxy.faces.size()) return target;
  }
}

// Displaces the grid by the fused heights and fills in the report's movement figures.
void Displace(ReliefGrid* grid, const FusedHeights& fused, double photo_pixels_per_level_pixel,
              ReliefReport* report) {
  std::vector<double> moved, moved_px;
  std::vector<uint8_t> vertex_moved(fused.height.size(), 0);
  for (size_t v = 0; v < fused.height.size(); ++v) {
    const double h = fused.height[v];
    if (h == 0.0) continue;
    vertex_moved[v] = 1;
    moved.push_back(std::abs(h));
    if (std::isfinite(fused.footprint[v])) moved_px.push_back(std::abs(h) / fused.footprint[v] * photo_pixels_per_level_pixel);
  }
  for (const auto& f : grid->mesh.faces) {
    const auto& p = grid->mesh.vertices;
    const double area = 0.5 * glm::length(glm::cross(p[f[1]] - p[f[0]], p[f[2]] - p[f[0]]));
    if (std::isfinite(fused.footprint[f[0]])) report->area_seen += area;
    if (vertex_moved[f[0]] || vertex_moved[f[1]] || vertex_moved[f[2]]) report->area_moved += area;
  }
  for (size_t v = 0; v < fused.height.size(); ++v) grid->mesh.vertices[v] += fused.height[v] * grid->normal[v];
  report->vertices_seen = fused.seen;
  report->vertices_answered = fused.answered;
  report->vertices_moved = moved.size();
  report->moved_median = Quantile(moved, 0.5);
  report->moved_p90 = Quantile(moved, 0.9);
  report->moved_max = moved.empty() ? 0.0 : *std::max_element(moved.begin(), moved.end());
  report->moved_median_px = Quantile(moved_px, 0.5);
  report->moved_p90_px = Quantile(moved_px, 0.9);
  report->moved_max_px = moved_px.empty() ? 0.0 : *std::max_element(moved_px.begin(), moved_px.end());
}

}  // namespace

bool ReliefOptions::Validate(std::string* why) const {
  if (stereo_size < 32) return *why = "--stereo-size must be at least 32 pixels", false;
  if (levels < 1 || levels > 6) return *why = "--levels must lie in [1, 6]", false;
  if (neighbours < 1) return *why = "--neighbours must be at least 1", false;
  if (!(band >= 0.0 && band < 1.0)) return *why = "--band must lie in [0, 1) (0: from the sparse points)", false;
  if (!(edge_pixels > 0.0) || max_segments < 1 || max_faces < 1 || !(simplify_pixels >= 0.0)) {
    return *why = "edge length, segments, faces and the simplification bound must be positive", false;
  }
  if (fusion.min_views < 1) return *why = "--min-views must be at least 1", false;
  return search.Validate(why);
}

namespace {

struct MeshPlan {
  std::vector<double> targets;  // per proxy face (GridTargets)
  size_t faces = 0, fixed = 0;  // the grid's faces; the process and the grid, bytes
};

// The resampled mesh within what the budget leaves beside the largest key photo with its
// neighbours; refuses, naming --memory-budget, when not even that fits beside the mesh.
MeshPlan PlanMesh(const StereoInputs& in, const TriangleMesh& proxy, const std::vector<double>& footprint,
                  const ReliefOptions& options, ReliefReport* report) {
  size_t key_most = 0;
  for (size_t k = 0; k < in.shells.size(); ++k) {
    key_most = std::max(key_most, KeyPhotoBytes(in, static_cast<int>(k), 0, 0, options));
  }
  // Per face: the mesh, and the votes one key photo casts (a vertex a face at most; WorkBytes).
  // As before batching, the mesh comes first: more key photos at once only speed the search up.
  size_t max_faces = options.max_faces;
  const size_t budget = options.memory_budget;
  if (budget > kProcessBytes + key_most) {
    max_faces = std::min(max_faces, (budget - kProcessBytes - key_most) / (kBytesPerGridFace + 12));
  } else if (budget > 0) {
    max_faces = 1;  // the proxy itself: the least there is, for the refusal below
  }
  MeshPlan plan;
  plan.targets = GridTargets(proxy, footprint, options, max_faces);
  plan.faces = ReliefGridFaces(proxy, plan.targets, options.max_segments);
  plan.fixed = kProcessBytes + plan.faces * kBytesPerGridFace;
  // A grid has fewer vertices than faces, but for a few per connected piece of the proxy.
  const size_t vertices = plan.faces + 3 * proxy.faces.size();
  size_t least = 0, worst = 0;
  for (size_t k = 0; k < in.shells.size(); ++k) {
    const size_t bytes = KeyPhotoBytes(in, static_cast<int>(k), vertices, plan.fixed, options);
    if (bytes > least) least = bytes, worst = k;
  }
  report->least_bytes = least;
  if (budget > 0 && least > budget) {
    const size_t pyramids = KeyPhotoBytes(in, static_cast<int>(worst), 0, 0, options);
    throw InputError("--memory-budget", "model-based stereo needs at least " + FormatBytes(least) +
                                            " (a key photo's and its neighbours' pyramids and its search " +
                                            FormatBytes(pyramids) + ", the process and the mesh " +
                                            FormatBytes(least - pyramids) +
                                            "), more than the budget of " + FormatBytes(budget));
  }
  return plan;
}

// Stages 1-3: what is known before any photo is decoded.
void PlanStereo(const Project& project, const LocalMesh& local, const LocalFrame& frame,
                const ReliefOptions& options, std::vector<StereoShell>* shells,
                std::vector<std::vector<int>>* neighbours, ReliefReport* report) {
  *shells = MakeStereoShells(project, local, frame, options.stereo_size, options.levels);
  report->photos = shells->size();
  if (shells->empty()) throw InputError(project.paths.sparse_dir.string(), "no registered images");
  report->stereo_scale = (*shells)[0].cameras[0].intrinsics.fx /
                         IdealPinholeOf(project.model.CameraOf(*(*shells)[0].image)).fx;
  const ReliefBandEstimate band = ReliefBand(project.model, *shells, local, frame);
  report->band = options.band > 0.0 ? options.band : band.band;
  report->band_from_points = options.band == 0.0;
  report->band_observations = band.observations;
  neighbours->assign(shells->size(), {});
  tbb::parallel_for(size_t{0}, shells->size(), [&](size_t k) {
    (*neighbours)[k] = SelectNeighbours(*shells, static_cast<int>(k), options.neighbours);
  });
}

}  // namespace

ReliefResult RefineProxyRelief(const Project& project, const ReliefOptions& options) {
  std::string why;
  VDTM_CHECK_MSG(options.Validate(&why), why.c_str());
  if (!project.mesh) throw InputError(project.paths.sparse_dir.string(), "the project has no proxy mesh to refine");
  const Stopwatch total;
  Stopwatch stage;
  ReliefResult result;
  ReliefReport& report = result.report;
  const TriangleMesh& proxy = *project.mesh;
  const LocalFrame frame = LocalFrameFor(proxy);
  const LocalMesh local = LocalMesh::Make(proxy, frame);
  std::vector<StereoShell> shells;
  std::vector<std::vector<int>> neighbours;
  PlanStereo(project, local, frame, options, &shells, &neighbours, &report);
  const std::vector<double> footprint = FaceFootprints(proxy, shells, frame);
  const StereoInputs in{project, local, frame, shells, neighbours, report.band};
  const MeshPlan mesh_plan = PlanMesh(in, proxy, footprint, options, &report);

  ReliefGrid grid = SubdivideForRelief(proxy, mesh_plan.targets, options.max_segments);
  report.proxy_faces = proxy.faces.size();
  report.grid_faces = grid.mesh.faces.size();
  std::vector<glm::vec3> local_vertices(grid.mesh.vertices.size());
  for (size_t v = 0; v < local_vertices.size(); ++v) local_vertices[v] = frame.ToLocal(grid.mesh.vertices[v]);
  report.seconds_setup = stage.Lap();

  ReliefMemory memory;
  memory.Add(mesh_plan.fixed);
  FusionEvidence evidence(local_vertices.size());
  VoteStore votes(local_vertices.size(), shells.size(),
                  options.scratch_dir.empty() ? std::filesystem::temp_directory_path() : options.scratch_dir);
  const BatchReport batches = SearchInBatches(in, {grid, local_vertices, &evidence, &votes}, options,
                                              options.memory_budget, mesh_plan.fixed, &memory);
  report.confident_fraction = batches.searched > 0 ? double(batches.confident) / batches.searched : 0.0;
  report.concurrent_searches = batches.most_keys;
  report.estimated_bytes = batches.planned_bytes;
  report.peak_bytes = memory.Peak();
  report.pyramid_loads = batches.loads;
  report.batches = batches.batches;
  report.votes = votes.Votes();
  report.vote_bytes = votes.Votes() * sizeof(VertexVote);
  report.spilled_bytes = votes.SpilledBytes();
  report.seconds_load = batches.seconds_load;
  report.seconds_search = stage.Lap();

  std::vector<glm::vec3> centres(shells.size());
  for (size_t k = 0; k < shells.size(); ++k) centres[k] = shells[k].cameras[0].center;
  FusionOptions fusion = options.fusion;
  fusion.fill_passes = static_cast<int>(std::ceil(options.fill_pixels / options.edge_pixels));
  const FusedHeights fused = FuseHeights(grid, local_vertices, centres, votes, std::move(evidence), fusion);
  Displace(&grid, fused, 1.0 / report.stereo_scale, &report);
  double closest = INFINITY;
  for (double f : footprint) closest = std::min(closest, f);
  const double bound = std::isfinite(closest) ? options.simplify_pixels * closest * report.stereo_scale : 0.0;
  SimplifiedMesh simplified = SimplifyMesh(grid.mesh, bound);
  result.mesh = std::move(simplified.mesh);
  report.simplify_error = simplified.error;
  report.output_faces = result.mesh.faces.size();
  report.seconds_mesh = stage.Lap();
  report.seconds_total = total.Seconds();
  return result;
}

std::string ReliefReport::Describe() const {
  return Format("photos    %zu, searched at %.3g of their size, band |ln(z/z_proxy)| <= %.3g (%s)\n"
                "stereo    %.1f %% of the searched pixels answered, up to %d key photos a batch (about %s, peak %s)\n"
                "batches   %zu, %zu pyramids loaded for %zu photos (%zu reloads); %zu votes, %s (%s spilled)\n"
                "mesh      %zu proxy faces -> %zu resampled -> %zu written (simplified within %.3g)\n"
                "moved     %zu of %zu seen vertices; %.1f %% of the seen surface (%.4g of %.4g)\n"
                "by        median %.4g, p90 %.4g, max %.4g (photo pixels: %.3g, %.3g, %.3g)\n"
                "time      %.2f s (setup %.2f, stereo %.2f of which loading %.2f, mesh %.2f)",
                photos, stereo_scale, band,
                band_from_points ? ("from " + std::to_string(band_observations) + " sparse observations").c_str()
                                 : "--band",
                100.0 * confident_fraction, concurrent_searches, FormatBytes(estimated_bytes).c_str(),
                FormatBytes(peak_bytes).c_str(), batches, pyramid_loads, photos, pyramid_loads - photos, votes,
                FormatBytes(vote_bytes).c_str(), FormatBytes(spilled_bytes).c_str(), proxy_faces,
                grid_faces, output_faces, simplify_error, vertices_moved, vertices_seen,
                area_seen > 0 ? 100.0 * area_moved / area_seen : 0.0, area_moved, area_seen, moved_median,
                moved_p90, moved_max, moved_median_px, moved_p90_px, moved_max_px, seconds_total, seconds_setup,
                seconds_search, seconds_load, seconds_mesh);
}

}  // namespace vdtm
