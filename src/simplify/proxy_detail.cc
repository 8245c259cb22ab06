#include "simplify/proxy_detail.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "core/stopwatch.h"
#include "importers/mesh/mesh_io.h"
#include "render/source_cache.h"
#include "simplify/mesh_simplify.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// Bumped whenever the reduction's result changes for the same inputs.
constexpr int kProxyDetailVersion = 1;

SourceKey ProxyKey(const ProxyDetailOptions& options, const Reconstruction& model,
                   const TriangleMesh& mesh) {
  SourceKeyHasher hasher;
  hasher.AddString("vdtm proxy detail");
  hasher.AddValue(kProxyDetailVersion);
  hasher.AddValue(mesh.vertices.size());
  hasher.Add(mesh.vertices.data(), mesh.vertices.size() * sizeof(glm::dvec3));
  hasher.AddValue(mesh.faces.size());
  hasher.Add(mesh.faces.data(), mesh.faces.size() * sizeof(mesh.faces[0]));
  for (const Image& image : model.images) {
    const Camera& camera = model.CameraOf(image);
    hasher.AddValue(static_cast<int>(camera.model));
    hasher.AddValue(camera.width);
    hasher.AddValue(camera.height);
    hasher.Add(camera.params.data(), camera.params.size() * sizeof(double));
    hasher.AddValue(image.cam_from_world.translation);
    hasher.AddValue(image.cam_from_world.rotation);
  }
  hasher.AddValue(static_cast<int>(options.mode));
  hasher.AddValue(options.faces);
  hasher.AddValue(options.error_pixels);
  hasher.AddValue(options.seen.max_dimension);
  hasher.AddValue(options.seen.depth_tolerance_pixels);
  return hasher.Finish();
}

nlohmann::json ReportJson(const ProxyDetailReport& r) {
  return {{"faces_before", r.faces_before},       {"unseen_dropped", r.unseen_dropped},
          {"faces_after", r.faces_after},         {"vertices_after", r.vertices_after},
          {"error_bound_pixels", r.error_bound_pixels}, {"error_pixels", r.error_pixels},
          {"error_world", r.error_world},         {"pixel_footprint", r.pixel_footprint}};
}

// The cached result of `key`, or false (a missing, unreadable or inconsistent entry is made
// again).
bool ReadCached(const fs::path& ply, const fs::path& json_path, TriangleMesh* mesh,
                ProxyDetailReport* report) {
  std::error_code error;
  if (!fs::is_regular_file(ply, error) || !fs::is_regular_file(json_path, error)) return false;
  try {
    std::ifstream in(json_path);
    const nlohmann::json j = nlohmann::json::parse(in);
    TriangleMesh cached = ReadMesh(ply);
    if (cached.faces.size() != j.at("faces_after").get<size_t>() ||
        cached.vertices.size() != j.at("vertices_after").get<size_t>()) {
      return false;
    }
    report->unseen_dropped = j.at("unseen_dropped").get<size_t>();
    report->faces_after = cached.faces.size();
    report->vertices_after = cached.vertices.size();
    report->error_bound_pixels = j.at("error_bound_pixels").get<double>();
    report->error_pixels = j.at("error_pixels").get<double>();
    report->error_world = j.at("error_world").get<double>();
    report->pixel_footprint = j.at("pixel_footprint").get<double>();
    *mesh = std::move(cached);
    return true;
  } catch (const std::exception&) {
    return false;  // a damaged entry: made again and replaced
  }
}

}  // namespace

bool ProxyDetailOptions::Validate(std::string* why) const {
  if (!(error_pixels > 0.0) || !std::isfinite(error_pixels)) {
    *why = "the mesh error bound must be a positive number of pixels";
    return false;
  }
  if (mode == Mode::kFaces && faces < 1) {
    *why = "the mesh face target must be at least 1";
    return false;
  }
  if (seen.max_dimension < 16 || !(seen.depth_tolerance_pixels > 0.0)) {
    *why = "the seen-face raster must be at least 16 pixels with a positive depth tolerance";
    return false;
  }
  return true;
}

void ParseMeshFaces(const std::string& text, ProxyDetailOptions* options) {
  if (text == "auto") {
    options->mode = ProxyDetailOptions::Mode::kAuto;
  } else if (text == "all") {
    options->mode = ProxyDetailOptions::Mode::kAll;
  } else {
    size_t used = 0;
    unsigned long long value = 0;
    try {
      value = std::stoull(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size() || value < 1 || text[0] == '-') {
      throw InputError("--mesh-faces", "expected a face count >= 1, auto or all, got '" + text + "'");
    }
    options->mode = ProxyDetailOptions::Mode::kFaces;
    options->faces = static_cast<size_t>(value);
  }
}

std::string ProxyDetailReport::Describe() const {
  if (!reduced) return Format("%zu faces, as loaded", faces_before);
  const std::string bound = error_bound_pixels > 0.0 ? Format("<= %.3g px", error_bound_pixels)
                                                     : "no bound: --mesh-faces N";
  return Format("%zu faces -> %zu unseen dropped -> %zu faces (error %.3g px of the photos, %s; "
                "%.3g world units), %s in %.2f s",
                faces_before, unseen_dropped, faces_after, error_pixels, bound, error_world,
                cache_hit ? "read from the cache" : cache_file.empty() ? "made" : "made and cached",
                seconds);
}

ProxyDetailReport ReduceProxy(const ProxyDetailOptions& options, const Reconstruction& model,
                              const fs::path& cache_dir, TriangleMesh* mesh) {
  std::string why;
  VDTM_CHECK_MSG(options.Validate(&why), why);
  const Stopwatch stopwatch;
  ProxyDetailReport report;
  report.faces_before = report.faces_after = mesh->faces.size();
  report.vertices_after = mesh->vertices.size();
  if (options.mode == ProxyDetailOptions::Mode::kAll ||
      (options.mode == ProxyDetailOptions::Mode::kAuto &&
       mesh->faces.size() <= ProxyDetailOptions::kAutoMinFaces) ||
      model.images.empty()) {
    return report;
  }
  report.reduced = true;
  fs::path ply, json_path;
  if (!cache_dir.empty()) {
    const std::string key = ProxyKey(options, model, *mesh).Hex();
    ply = cache_dir / (key + ".proxy.ply");
    json_path = cache_dir / (key + ".proxy.json");
    report.cache_file = ply;
    if (ReadCached(ply, json_path, mesh, &report)) {
      report.cache_hit = true;
      report.seconds = stopwatch.Seconds();
      return report;
    }
  }

  const SeenFaces seen = FindSeenFaces(*mesh, model, options.seen);
  report.unseen_dropped = mesh->faces.size() - seen.seen_count;
  report.pixel_footprint = seen.pixel_footprint;
  TriangleMesh kept = KeepFaces(*mesh, seen.seen);
  if (options.mode == ProxyDetailOptions::Mode::kAuto) {
    report.error_bound_pixels = options.error_pixels;
    const double max_error =
        std::isfinite(seen.pixel_footprint) ? options.error_pixels * seen.pixel_footprint : 0.0;
    SimplifiedMesh simplified = SimplifyMesh(kept, max_error);
    kept = std::move(simplified.mesh);
    report.error_world = simplified.error;
  } else {
    SimplifiedMesh simplified = SimplifyMesh(kept, std::numeric_limits<double>::infinity(), options.faces);
    kept = std::move(simplified.mesh);
    report.error_world = simplified.error;
  }
  report.error_pixels = std::isfinite(seen.pixel_footprint) && seen.pixel_footprint > 0.0
                            ? report.error_world / seen.pixel_footprint
                            : 0.0;
  report.faces_after = kept.faces.size();
  report.vertices_after = kept.vertices.size();
  if (kept.faces.empty()) {
    // No photo sees any face: nothing to model; the mesh stays as loaded so the caller's
    // messages (empty renders, zero coverage) speak of the user's mesh.
    report.reduced = false;
    report.faces_after = mesh->faces.size();
    report.vertices_after = mesh->vertices.size();
    return report;
  }
  *mesh = std::move(kept);
  if (!ply.empty()) {
    WritePly(ply, *mesh);
    WriteFileAtomically(json_path, [&](std::ostream& out) { out << ReportJson(report).dump(2) << "\n"; });
  }
  report.seconds = stopwatch.Seconds();
  return report;
}

}  // namespace vdtm
