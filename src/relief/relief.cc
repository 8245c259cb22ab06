#include "relief/relief.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/error.h"
#include "core/memory_budget.h"
#include "core/quantile.h"
#include "relief/relief_setup.h"
#include "relief/relief_subdivide.h"
#include "relief/stereo_view.h"
#include "render/rasterizer.h"
#include "simplify/mesh_simplify.h"

namespace vdtm {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// Bytes one key photo's search holds at its finest level of `pixels`: three cost volumes
// (data, with the prior, aggregated) of the fine steps, each neighbour's cost map and the warp
// buffers; the coarser levels need less.
size_t SearchBytes(size_t pixels, const ReliefOptions& o) {
  const size_t fine = 3 * 4 * static_cast<size_t>(o.search.fine_hypotheses);
  const size_t coarse = 3 * 4 * static_cast<size_t>(o.search.coarse_hypotheses) / 4;
  return pixels * (std::max(fine, coarse) + 4 * static_cast<size_t>(o.neighbours) + 64);
}

// Grid and fusion bytes per resampled face: the mesh (faces, vertices, normals, heights, rings)
// and meshoptimizer's working set.
constexpr size_t kBytesPerGridFace = 160;
// The process itself (code of vdtm and its libraries, thread stacks, the allocator's slack):
// 25-30 MB resident measured, rounded up.
constexpr size_t kProcessBytes = size_t{48} << 20;

size_t LargestFinestLevel(const std::vector<StereoView>& views) {
  size_t largest = 0;
  for (const StereoView& v : views) largest = std::max(largest, v.levels[0].grey.total());
  return largest;
}

std::vector<ReliefDepthMap> SearchAll(const std::vector<StereoView>& views, double band,
                                      const ReliefOptions& options, int concurrency) {
  std::vector<ReliefDepthMap> maps(views.size());
  tbb::task_arena arena(concurrency);
  arena.execute([&] {
    tbb::parallel_for(size_t{0}, views.size(), [&](size_t k) {
      std::vector<const StereoView*> nbrs;
      for (int j : SelectNeighbours(views, static_cast<int>(k), options.neighbours)) nbrs.push_back(&views[j]);
      if (nbrs.empty()) {
        maps[k].offset = cv::Mat(views[k].levels[0].grey.size(), CV_32F, cv::Scalar(NAN));
        return;
      }
      maps[k] = SearchReliefDepth(views[k], nbrs, band, options.search);
    });
  });
  return maps;
}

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

ReliefResult RefineProxyRelief(const Project& project, const ReliefOptions& options) {
  std::string why;
  VDTM_CHECK_MSG(options.Validate(&why), why.c_str());
  if (!project.mesh) throw InputError(project.paths.sparse_dir.string(), "the project has no proxy mesh to refine");
  const auto start = std::chrono::steady_clock::now();
  ReliefResult result;
  ReliefReport& report = result.report;
  const TriangleMesh& proxy = *project.mesh;
  const LocalFrame frame = LocalFrameFor(proxy);
  const LocalMesh local = LocalMesh::Make(proxy, frame);
  const size_t view_bytes = StereoViewBytes(project, options.stereo_size, options.levels) + kProcessBytes;
  if (options.memory_budget > 0 && view_bytes > options.memory_budget) {
    throw InputError("--memory-budget", "the photos' stereo pyramids (and the process) need " + FormatBytes(view_bytes) +
                                            ", more than the budget of " + FormatBytes(options.memory_budget));
  }
  const std::vector<StereoView> views = LoadStereoViews(project, local, frame, options.stereo_size, options.levels);
  report.seconds_load = Seconds(start);
  report.photos = views.size();
  if (views.empty()) throw InputError(project.paths.sparse_dir.string(), "no registered images");
  report.stereo_scale = views[0].levels[0].camera.intrinsics.fx / IdealPinholeOf(project.model.CameraOf(*views[0].image)).fx;
  const ReliefBandEstimate band = ReliefBand(project.model, views, frame);
  report.band = options.band > 0.0 ? options.band : band.band;
  report.band_from_points = options.band == 0.0;
  report.band_observations = band.observations;

  const std::vector<double> footprint = FaceFootprints(proxy, views, frame);
  const size_t per_search = SearchBytes(LargestFinestLevel(views), options);
  // Within a budget the resampled mesh takes what the photos and one search leave.
  size_t max_faces = options.max_faces;
  if (options.memory_budget > view_bytes + per_search) {
    max_faces = std::min(max_faces, (options.memory_budget - view_bytes - per_search) / kBytesPerGridFace);
  }
  const std::vector<double> targets = GridTargets(proxy, footprint, options, max_faces);
  const size_t grid_bytes = ReliefGridFaces(proxy, targets, options.max_segments) * kBytesPerGridFace;
  const size_t fixed = view_bytes + grid_bytes;
  if (options.memory_budget > 0 && fixed + per_search > options.memory_budget) {
    throw InputError("--memory-budget", "model-based stereo needs at least " + FormatBytes(fixed + per_search) +
                                            " (photos " + FormatBytes(view_bytes) + ", one search " +
                                            FormatBytes(per_search) + ", mesh " + FormatBytes(grid_bytes) +
                                            "), more than the budget of " + FormatBytes(options.memory_budget));
  }
  int concurrency = tbb::this_task_arena::max_concurrency();
  if (options.memory_budget > 0) {
    concurrency = static_cast<int>(std::clamp<size_t>((options.memory_budget - fixed) / per_search, 1, concurrency));
  }
  report.concurrent_searches = concurrency;
  report.estimated_bytes = fixed + per_search * static_cast<size_t>(concurrency);

  const auto search_start = std::chrono::steady_clock::now();
  const std::vector<ReliefDepthMap> maps = SearchAll(views, report.band, options, concurrency);
  size_t searched = 0, confident = 0;
  for (const ReliefDepthMap& m : maps) searched += m.searched, confident += m.confident;
  report.confident_fraction = searched > 0 ? double(confident) / searched : 0.0;
  report.seconds_search = Seconds(search_start);

  const auto mesh_start = std::chrono::steady_clock::now();
  ReliefGrid grid = SubdivideForRelief(proxy, targets, options.max_segments);
  report.proxy_faces = proxy.faces.size();
  report.grid_faces = grid.mesh.faces.size();
  std::vector<glm::vec3> local_vertices(grid.mesh.vertices.size());
  for (size_t v = 0; v < local_vertices.size(); ++v) local_vertices[v] = frame.ToLocal(grid.mesh.vertices[v]);
  FusionOptions fusion = options.fusion;
  fusion.fill_passes = static_cast<int>(std::ceil(options.fill_pixels / options.edge_pixels));
  const FusedHeights fused = FuseHeights(grid, local_vertices, views, maps, fusion);
  Displace(&grid, fused, 1.0 / report.stereo_scale, &report);
  double closest = INFINITY;
  for (double f : footprint) closest = std::min(closest, f);
  const double bound = std::isfinite(closest) ? options.simplify_pixels * closest * report.stereo_scale : 0.0;
  SimplifiedMesh simplified = SimplifyMesh(grid.mesh, bound);
  result.mesh = std::move(simplified.mesh);
  report.simplify_error = simplified.error;
  report.output_faces = result.mesh.faces.size();
  report.seconds_mesh = Seconds(mesh_start);
  report.seconds_total = Seconds(start);
  return result;
}

std::string ReliefReport::Describe() const {
  char text[1536];
  std::snprintf(text, sizeof(text),
                "photos    %zu, searched at %.3g of their size, band |ln(z/z_proxy)| <= %.3g (%s)\n"
                "stereo    %.1f %% of the searched pixels answered, %d photos at once (about %s)\n"
                "mesh      %zu proxy faces -> %zu resampled -> %zu written (simplified within %.3g)\n"
                "moved     %zu of %zu seen vertices; %.1f %% of the seen surface (%.4g of %.4g)\n"
                "by        median %.4g, p90 %.4g, max %.4g (photo pixels: %.3g, %.3g, %.3g)\n"
                "time      %.2f s (load %.2f, stereo %.2f, mesh %.2f)",
                photos, stereo_scale, band,
                band_from_points ? ("from " + std::to_string(band_observations) + " sparse observations").c_str()
                                 : "--band",
                100.0 * confident_fraction, concurrent_searches, FormatBytes(estimated_bytes).c_str(), proxy_faces,
                grid_faces, output_faces, simplify_error, vertices_moved, vertices_seen,
                area_seen > 0 ? 100.0 * area_moved / area_seen : 0.0, area_moved, area_seen, moved_median,
                moved_p90, moved_max, moved_median_px, moved_p90_px, moved_max_px, seconds_total, seconds_load,
                seconds_search, seconds_mesh);
  return text;
}

}  // namespace vdtm
