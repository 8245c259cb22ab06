#include "inspect/project_info.h"

#include <algorithm>

#include <tbb/parallel_for.h>

#include "core/format.h"
#include "core/memory_budget.h"
#include "importers/mesh/point_cloud.h"
#include "render/coverage.h"
#include "render/source_view.h"

namespace vdtm {
namespace {

nlohmann::json BoxJson(const BoundingBox& box) {
  if (box.empty) return nullptr;
  return {{"min", {box.min.x, box.min.y, box.min.z}},
          {"max", {box.max.x, box.max.y, box.max.z}},
          {"diagonal", box.Diagonal()}};
}

std::string BoxText(const BoundingBox& box) {
  if (box.empty) return "(empty)";
  return Format("[%.6g %.6g %.6g] .. [%.6g %.6g %.6g] (diagonal %.6g)", box.min.x, box.min.y,
                box.min.z, box.max.x, box.max.y, box.max.z, box.Diagonal());
}

const char* StateName(ImageFileStatus::State state) {
  switch (state) {
    case ImageFileStatus::State::kOk: return "ok";
    case ImageFileStatus::State::kMissing: return "missing";
    case ImageFileStatus::State::kUnreadable: return "unreadable";
    case ImageFileStatus::State::kWrongSize: return "wrong size";
    case ImageFileStatus::State::kBadMask: return "bad mask";
  }
  return "?";
}

double MeanTrackLength(const Reconstruction& model, const ProjectInfo& info) {
  return model.points3D.empty() ? 0.0 : double(info.track_total) / model.points3D.size();
}

double MeanReprojectionError(const Reconstruction& model, const ProjectInfo& info) {
  return model.points3D.empty() ? 0.0 : info.error_total / model.points3D.size();
}

}  // namespace

ProjectInfo ComputeProjectInfo(const Project& project, const ProjectInfoOptions& options) {
  const Reconstruction& model = project.model;
  ProjectInfo info;
  info.project_dir = options.project_dir;
  info.files = CheckImageFiles(project);

  info.coverage.assign(model.images.size(), -1.0);
  if (project.mesh) {
    tbb::parallel_for(size_t{0}, model.images.size(), [&](size_t i) {
      const Image& image = model.images[i];
      info.coverage[i] = ProxyCoverageFraction(model.CameraOf(image), image.cam_from_world,
                                               *project.mesh, options.coverage_resolution);
    });
  }

  for (const Image& image : model.images) info.camera_box.Extend(image.CenterInWorld());
  for (const Point3D& point : model.points3D) {
    info.point_box.Extend(point.xyz);
    info.track_total += point.track.size();
    info.error_total += point.error;
  }
  if (project.mesh) info.mesh_box = ComputeBoundingBox(*project.mesh);
  for (const BoundingBox* box : {&info.camera_box, &info.point_box, &info.mesh_box}) {
    if (!box->empty) {
      info.scene_box.Extend(box->min);
      info.scene_box.Extend(box->max);
    }
  }
  for (const Image& image : model.images) info.masks_found += !project.MaskPath(image).empty();
  info.problems = ProjectProblems(project, info.files);

  // What rendering will model of the mesh (simplify/proxy_detail.h), on a copy.
  if (project.mesh) {
    TriangleMesh reduced = *project.mesh;
    info.detail = ReduceProxy(options.mesh_detail, model, options.prepared_cache_dir, &reduced);
  }
  if (!project.paths.fused_path.empty()) {
    info.fused_points = PlyVertexCount(project.paths.fused_path);
  }

  // What rendering this project will hold in memory and where its prepared sources go.
  info.memory_budget = options.memory_budget;
  info.memory_budget_given = options.memory_budget_given;
  info.physical_memory = PhysicalMemoryBytes();
  info.cache_dir = options.cache_dir;
  info.cache = MeasureCache(options.cache_dir);
  info.cache_limit = options.cache_limit;
  // Each photo as --source-precision auto keeps it: half floats for 16-bit and float files (as
  // CheckImageFiles decoded them; a photo that cannot be read counts as 8-bit here).
  const size_t faces = project.mesh ? project.mesh->faces.size() : 0;
  for (const ImageFileStatus& status : info.files) {
    const TexelFormat format = status.wide ? TexelFormat::kHalf : TexelFormat::kSrgb8;
    const Camera& camera = model.CameraOf(*status.image);
    const double bytes = SourceBytesPerPixel(faces, format) * camera.width * camera.height;
    info.largest_source = std::max(info.largest_source, static_cast<size_t>(bytes));
    info.wide_sources |= status.wide;
  }

  // The default fly-around's choice (flyaround frames the mesh; without one, the scene).
  if (!model.images.empty()) {
    info.auto_path = MakeAutoPath(model, project.mesh ? info.mesh_box : info.scene_box);
  }
  return info;
}

nlohmann::json ProjectInfoJson(const Project& project, const ProjectInfo& info) {
  const Reconstruction& model = project.model;
  const ProxyDetailReport& detail = info.detail;
  nlohmann::json out;
  if (info.auto_path) {
    out["path"] = {{"span_deg", info.auto_path->coverage.span_deg},
                   {"largest_gap_deg", info.auto_path->coverage.largest_gap_deg},
                   {"surrounds", info.auto_path->coverage.surrounds},
                   {"auto", info.auto_path->description}};
  } else {
    out["path"] = nullptr;
  }
  out["memory"] = {{"budget_bytes", info.memory_budget},
                   {"physical_bytes", info.physical_memory},
                   {"largest_source_bytes", info.largest_source},
                   {"wide_sources", info.wide_sources}};
  out["cache"] = {{"dir", info.cache_dir.string()}, {"files", info.cache.files},
                  {"bytes", info.cache.bytes}, {"limit_bytes", info.cache_limit}};
  out["usable"] = info.problems.empty();
  if (!info.problems.empty()) out["error"] = info.problems.front();
  out["problems"] = info.problems;
  out["paths"] = {{"images", project.paths.images_dir.string()},
                  {"sparse", project.paths.sparse_dir.string()},
                  {"format", project.format == ColmapFormat::kBinary ? "binary" : "text"},
                  {"masks", project.paths.masks_dir.string()},
                  {"mesh", project.paths.mesh_path.string()}};
  for (const Camera& camera : model.cameras) {
    out["cameras"].push_back({{"id", camera.camera_id},
                              {"model", GetCameraModel(camera.model).name},
                              {"width", camera.width},
                              {"height", camera.height},
                              {"params", camera.params}});
  }
  out["images"] = {{"registered", model.images.size()}, {"masks_found", info.masks_found}};
  out["points3D"] = {{"count", model.points3D.size()},
                     {"mean_track_length", MeanTrackLength(model, info)},
                     {"mean_reprojection_error", MeanReprojectionError(model, info)}};
  if (project.mesh) {
    out["mesh"] = {{"vertices", project.mesh->vertices.size()},
                   {"faces", project.mesh->faces.size()},
                   {"polygons_in_file", project.mesh_report.polygons},
                   {"degenerate_dropped", project.mesh_report.degenerate_dropped},
                   {"bounding_box", BoxJson(info.mesh_box)},
                   {"render", {{"reduced", detail.reduced},
                               {"faces", detail.faces_after},
                               {"unseen_dropped", detail.unseen_dropped},
                               {"error_bound_pixels", detail.error_bound_pixels},
                               {"error_pixels", detail.error_pixels},
                               {"cache_file", detail.cache_file.string()}}}};
    for (const auto& other : project.paths.other_meshes) {
      out["mesh"]["not_used"].push_back(other.string());
    }
  } else {
    out["mesh"] = nullptr;
  }
  out["fused_points"] = project.paths.fused_path.empty()
                            ? nlohmann::json(nullptr)
                            : nlohmann::json({{"file", project.paths.fused_path.string()},
                                              {"points", info.fused_points}});
  out["bounds"] = {{"cameras", BoxJson(info.camera_box)}, {"points3D", BoxJson(info.point_box)},
                   {"scene", BoxJson(info.scene_box)}};
  out["warnings"] = project.warnings;
  for (size_t i = 0; i < model.images.size(); ++i) {
    const Image& image = model.images[i];
    const glm::dvec3 center = image.CenterInWorld();
    nlohmann::json photo = {{"id", image.image_id},
                            {"name", image.name},
                            {"camera", image.camera_id},
                            {"centre", {center.x, center.y, center.z}},
                            {"points2D", image.points2D.size()},
                            {"file", StateName(info.files[i].state)},
                            {"has_mask", !project.MaskPath(image).empty()}};
    photo["proxy_coverage"] =
        info.coverage[i] >= 0.0 ? nlohmann::json(info.coverage[i]) : nlohmann::json(nullptr);
    if (!info.files[i].message.empty()) photo["error"] = info.files[i].message;
    out["photos"].push_back(photo);
  }
  return out;
}

namespace {

// The text report's memory budget and source cache lines.
void WriteMemoryAndCache(const ProjectInfo& info, std::FILE* out) {
  std::fprintf(out, "memory    budget %s (%s; machine %s), a whole prepared source up to %s%s\n",
               FormatBytes(info.memory_budget).c_str(),
               info.memory_budget_given ? "--memory-budget" : "default, half the machine's",
               FormatBytes(info.physical_memory).c_str(), FormatBytes(info.largest_source).c_str(),
               info.wide_sources ? " (photos of more than 8 bits kept as half floats; "
                                   "--source-precision 8 halves their colour)"
                                 : "");
  std::fprintf(out, "cache     %s: %zu prepared sources, %s (limit %s)\n",
               info.cache_dir.string().c_str(), info.cache.files,
               FormatBytes(info.cache.bytes).c_str(),
               info.cache_limit == 0 ? "none" : FormatBytes(info.cache_limit).c_str());
}

}  // namespace

void WriteProjectInfoText(const Project& project, const ProjectInfo& info, std::FILE* out) {
  const Reconstruction& model = project.model;
  const std::vector<ImageFileStatus>& files = info.files;
  std::fprintf(out, "project   %s\n", info.project_dir.string().c_str());
  std::fprintf(out, "model     %s (%s)\n", project.paths.sparse_dir.string().c_str(),
               project.format == ColmapFormat::kBinary ? "binary" : "text");
  std::fprintf(out, "cameras   %zu\n", model.cameras.size());
  for (const Camera& camera : model.cameras) {
    std::fprintf(out, "  camera %u  %s %llux%llu  params", camera.camera_id,
                 std::string(GetCameraModel(camera.model).name).c_str(),
                 static_cast<unsigned long long>(camera.width),
                 static_cast<unsigned long long>(camera.height));
    for (double p : camera.params) std::fprintf(out, " %.9g", p);
    std::fprintf(out, "  (%s)\n", std::string(GetCameraModel(camera.model).params_info).c_str());
  }
  size_t ok = 0;
  for (const ImageFileStatus& status : files) ok += status.state == ImageFileStatus::State::kOk;
  std::fprintf(out, "images    %zu registered, %zu files ok", model.images.size(), ok);
  if (ok != files.size()) std::fprintf(out, ", %zu with problems", files.size() - ok);
  std::fprintf(out, "\n");
  for (const ImageFileStatus& status : files) {
    if (status.state != ImageFileStatus::State::kOk) std::fprintf(out, "  %s\n", status.message.c_str());
  }
  if (project.paths.masks_dir.empty()) {
    std::fprintf(out, "masks     none (no masks folder)\n");
  } else {
    std::fprintf(out, "masks     %zu of %zu images have a mask in %s\n", info.masks_found,
                 model.images.size(), project.paths.masks_dir.string().c_str());
  }
  std::fprintf(out, "points3D  %zu, mean track length %.3g, mean reprojection error %.3g px\n",
               model.points3D.size(), MeanTrackLength(model, info),
               MeanReprojectionError(model, info));
  if (project.mesh) {
    std::fprintf(out, "mesh      %s: %zu vertices, %zu faces (%zu polygons in file, %zu degenerate dropped)\n",
                 project.paths.mesh_path.string().c_str(), project.mesh->vertices.size(),
                 project.mesh->faces.size(), project.mesh_report.polygons,
                 project.mesh_report.degenerate_dropped);
    std::fprintf(out, "  bounding box %s\n", BoxText(info.mesh_box).c_str());
    if (info.detail.reduced) std::fprintf(out, "  rendered as %s\n", info.detail.Describe().c_str());
    for (const auto& other : project.paths.other_meshes) {
      std::fprintf(out, "  not used: %s (give it with --mesh to render on it)\n", other.string().c_str());
    }
  } else {
    std::fprintf(out, "mesh      none: no proxy.ply, proxy.obj, meshed-poisson.ply or meshed-delaunay.ply in the project (give one with --mesh, or fit one with `vdtm proxy`)\n");
  }
  if (!project.paths.fused_path.empty()) {
    std::fprintf(out, "fused     %s: %llu points (COLMAP's stereo fusion; not rendered)\n",
                 project.paths.fused_path.string().c_str(),
                 static_cast<unsigned long long>(info.fused_points));
  }
  std::fprintf(out, "bounds    cameras  %s\n", BoxText(info.camera_box).c_str());
  std::fprintf(out, "          points3D %s\n", BoxText(info.point_box).c_str());
  std::fprintf(out, "          scene    %s\n", BoxText(info.scene_box).c_str());
  if (info.auto_path) {
    std::fprintf(out, "path      the cameras span %.0f deg of azimuth around the subject (largest gap %.0f deg)\n",
                 info.auto_path->coverage.span_deg, info.auto_path->coverage.largest_gap_deg);
    std::fprintf(out, "          --path auto: %s\n", info.auto_path->description.c_str());
  }
  WriteMemoryAndCache(info, out);
  for (const std::string& warning : project.warnings) std::fprintf(out, "warning   %s\n", warning.c_str());
  std::fprintf(out, "photos\n");
  for (size_t i = 0; i < model.images.size(); ++i) {
    const Image& image = model.images[i];
    const glm::dvec3 c = image.CenterInWorld();
    std::fprintf(out, "  %-24s camera %u  centre [%.6g %.6g %.6g]  %zu points2D  %s",
                 image.name.c_str(), image.camera_id, c.x, c.y, c.z, image.points2D.size(),
                 StateName(files[i].state));
    if (!project.MaskPath(image).empty()) std::fprintf(out, "  mask");
    if (info.coverage[i] >= 0.0) std::fprintf(out, "  proxy covers %.1f%%", 100.0 * info.coverage[i]);
    std::fprintf(out, "\n");
  }
}

}  // namespace vdtm
