// `vdtm info PROJECT`: load and validate everything, print what is there.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include "cli/commands.h"
#include "cli/mesh_flags.h"
#include "cli/project_flags.h"
#include "cli/source_flags.h"
#include "core/format.h"
#include "importers/mesh/point_cloud.h"
#include "path/auto_path.h"
#include "render/coverage.h"

namespace vdtm::cli {
namespace {

struct InfoOptions {
  ProjectOptions project;
  bool json = false;
  int coverage_resolution = 256;
  SourceFlags sources;
  MeshFlags mesh;
};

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

int RunInfo(InfoOptions& options) {
  const Project project = LoadProject(options.project);
  const Reconstruction& model = project.model;
  const std::vector<ImageFileStatus> files = CheckImageFiles(project);

  std::vector<double> coverage(model.images.size(), -1.0);
  if (project.mesh) {
    tbb::parallel_for(size_t{0}, model.images.size(), [&](size_t i) {
      const Image& image = model.images[i];
      coverage[i] = ProxyCoverageFraction(model.CameraOf(image), image.cam_from_world, *project.mesh,
                                          options.coverage_resolution);
    });
  }

  BoundingBox camera_box, point_box, mesh_box, scene_box;
  for (const Image& image : model.images) camera_box.Extend(image.CenterInWorld());
  size_t track_total = 0;
  double error_total = 0.0;
  for (const Point3D& point : model.points3D) {
    point_box.Extend(point.xyz);
    track_total += point.track.size();
    error_total += point.error;
  }
  if (project.mesh) mesh_box = ComputeBoundingBox(*project.mesh);
  for (const BoundingBox* box : {&camera_box, &point_box, &mesh_box}) {
    if (!box->empty) {
      scene_box.Extend(box->min);
      scene_box.Extend(box->max);
    }
  }
  size_t masks_found = 0;
  for (const Image& image : model.images) masks_found += !project.MaskPath(image).empty();
  const std::vector<std::string> problems = ProjectProblems(project, files);

  // What rendering will model of the mesh (simplify/proxy_detail.h), on a copy.
  ProxyDetailReport detail;
  if (project.mesh) {
    Project reduced = project;
    detail = ReduceProjectMesh(&reduced, options.mesh, &options.sources);
  }
  uint64_t fused_points = 0;
  if (!project.paths.fused_path.empty()) fused_points = PlyVertexCount(project.paths.fused_path);

  // What rendering this project will hold in memory and where its prepared sources go.
  const size_t budget = options.sources.Budget();
  const std::filesystem::path cache_dir = options.sources.CacheDir();
  const CacheUsage cache = MeasureCache(cache_dir);
  const size_t cache_limit = options.sources.CacheLimit(cache_dir);
  size_t largest_source = 0;
  for (const Camera& camera : model.cameras) {
    const double per_pixel = SourceBytesPerPixel(project.mesh ? project.mesh->faces.size() : 0);
    largest_source = std::max(largest_source,
                              static_cast<size_t>(per_pixel * camera.width * camera.height));
  }

  // The default fly-around's choice (flyaround frames the mesh; without one, the scene).
  std::optional<AutoPath> auto_path;
  if (!model.images.empty()) auto_path = MakeAutoPath(model, project.mesh ? mesh_box : scene_box);

  if (options.json) {
    nlohmann::json out;
    if (auto_path) {
      out["path"] = {{"span_deg", auto_path->coverage.span_deg},
                     {"largest_gap_deg", auto_path->coverage.largest_gap_deg},
                     {"surrounds", auto_path->coverage.surrounds},
                     {"auto", auto_path->description}};
    } else {
      out["path"] = nullptr;
    }
    out["memory"] = {{"budget_bytes", budget},
                     {"physical_bytes", PhysicalMemoryBytes()},
                     {"largest_source_bytes", largest_source}};
    out["cache"] = {{"dir", cache_dir.string()}, {"files", cache.files}, {"bytes", cache.bytes},
                    {"limit_bytes", cache_limit}};
    out["usable"] = problems.empty();
    if (!problems.empty()) out["error"] = problems.front();
    out["problems"] = problems;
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
    out["images"] = {{"registered", model.images.size()}, {"masks_found", masks_found}};
    out["points3D"] = {{"count", model.points3D.size()},
                       {"mean_track_length", model.points3D.empty() ? 0.0 : double(track_total) / model.points3D.size()},
                       {"mean_reprojection_error", model.points3D.empty() ? 0.0 : error_total / model.points3D.size()}};
    if (project.mesh) {
      out["mesh"] = {{"vertices", project.mesh->vertices.size()},
                     {"faces", project.mesh->faces.size()},
                     {"polygons_in_file", project.mesh_report.polygons},
                     {"degenerate_dropped", project.mesh_report.degenerate_dropped},
                     {"bounding_box", BoxJson(mesh_box)},
                     {"render", {{"reduced", detail.reduced},
                                 {"faces", detail.faces_after},
                                 {"unseen_dropped", detail.unseen_dropped},
                                 {"error_bound_pixels", detail.error_bound_pixels},
                                 {"error_pixels", detail.error_pixels},
                                 {"cache_file", detail.cache_file.string()}}}};
      for (const auto& other : project.paths.other_meshes) out["mesh"]["not_used"].push_back(other.string());
    } else {
      out["mesh"] = nullptr;
    }
    out["fused_points"] = project.paths.fused_path.empty()
                              ? nlohmann::json(nullptr)
                              : nlohmann::json({{"file", project.paths.fused_path.string()},
                                                {"points", fused_points}});
    out["bounds"] = {{"cameras", BoxJson(camera_box)}, {"points3D", BoxJson(point_box)},
                     {"scene", BoxJson(scene_box)}};
    out["warnings"] = project.warnings;
    for (size_t i = 0; i < model.images.size(); ++i) {
      const Image& image = model.images[i];
      const glm::dvec3 centre = image.CenterInWorld();
      nlohmann::json photo = {{"id", image.image_id},
                              {"name", image.name},
                              {"camera", image.camera_id},
                              {"centre", {centre.x, centre.y, centre.z}},
                              {"points2D", image.points2D.size()},
                              {"file", StateName(files[i].state)},
                              {"has_mask", !project.MaskPath(image).empty()}};
      photo["proxy_coverage"] = coverage[i] >= 0.0 ? nlohmann::json(coverage[i]) : nlohmann::json(nullptr);
      if (!files[i].message.empty()) photo["error"] = files[i].message;
      out["photos"].push_back(photo);
    }
    std::cout << out.dump(2) << "\n";
  } else {
    std::printf("project   %s\n", options.project.project_dir.string().c_str());
    std::printf("model     %s (%s)\n", project.paths.sparse_dir.string().c_str(),
                project.format == ColmapFormat::kBinary ? "binary" : "text");
    std::printf("cameras   %zu\n", model.cameras.size());
    for (const Camera& camera : model.cameras) {
      std::printf("  camera %u  %s %llux%llu  params", camera.camera_id,
                  std::string(GetCameraModel(camera.model).name).c_str(),
                  static_cast<unsigned long long>(camera.width),
                  static_cast<unsigned long long>(camera.height));
      for (double p : camera.params) std::printf(" %.9g", p);
      std::printf("  (%s)\n", std::string(GetCameraModel(camera.model).params_info).c_str());
    }
    size_t ok = 0;
    for (const ImageFileStatus& status : files) ok += status.state == ImageFileStatus::State::kOk;
    std::printf("images    %zu registered, %zu files ok", model.images.size(), ok);
    if (ok != files.size()) std::printf(", %zu with problems", files.size() - ok);
    std::printf("\n");
    for (const ImageFileStatus& status : files) {
      if (status.state != ImageFileStatus::State::kOk) std::printf("  %s\n", status.message.c_str());
    }
    if (project.paths.masks_dir.empty()) {
      std::printf("masks     none (no masks folder)\n");
    } else {
      std::printf("masks     %zu of %zu images have a mask in %s\n", masks_found, model.images.size(),
                  project.paths.masks_dir.string().c_str());
    }
    std::printf("points3D  %zu, mean track length %.3g, mean reprojection error %.3g px\n",
                model.points3D.size(),
                model.points3D.empty() ? 0.0 : double(track_total) / model.points3D.size(),
                model.points3D.empty() ? 0.0 : error_total / model.points3D.size());
    if (project.mesh) {
      std::printf("mesh      %s: %zu vertices, %zu faces (%zu polygons in file, %zu degenerate dropped)\n",
                  project.paths.mesh_path.string().c_str(), project.mesh->vertices.size(),
                  project.mesh->faces.size(), project.mesh_report.polygons,
                  project.mesh_report.degenerate_dropped);
      std::printf("  bounding box %s\n", BoxText(mesh_box).c_str());
      if (detail.reduced) std::printf("  rendered as %s\n", detail.Describe().c_str());
      for (const auto& other : project.paths.other_meshes) {
        std::printf("  not used: %s (give it with --mesh to render on it)\n", other.string().c_str());
      }
    } else {
      std::printf("mesh      none: no proxy.ply, proxy.obj, meshed-poisson.ply or meshed-delaunay.ply in the project (give one with --mesh, or fit one with `vdtm proxy`)\n");
    }
    if (!project.paths.fused_path.empty()) {
      std::printf("fused     %s: %llu points (COLMAP's stereo fusion; not rendered)\n",
                  project.paths.fused_path.string().c_str(),
                  static_cast<unsigned long long>(fused_points));
    }
    std::printf("bounds    cameras  %s\n", BoxText(camera_box).c_str());
    std::printf("          points3D %s\n", BoxText(point_box).c_str());
    std::printf("          scene    %s\n", BoxText(scene_box).c_str());
    if (auto_path) {
      std::printf("path      the cameras span %.0f deg of azimuth around the subject (largest gap %.0f deg)\n",
                  auto_path->coverage.span_deg, auto_path->coverage.largest_gap_deg);
      std::printf("          --path auto: %s\n", auto_path->description.c_str());
    }
    std::printf("memory    budget %s (%s; machine %s), a whole prepared source up to %s\n",
                FormatBytes(budget).c_str(),
                options.sources.memory_budget.empty() ? "default, half the machine's" : "--memory-budget",
                FormatBytes(PhysicalMemoryBytes()).c_str(), FormatBytes(largest_source).c_str());
    std::printf("cache     %s: %zu prepared sources, %s (limit %s)\n", cache_dir.string().c_str(),
                cache.files, FormatBytes(cache.bytes).c_str(),
                cache_limit == 0 ? "none" : FormatBytes(cache_limit).c_str());
    for (const std::string& warning : project.warnings) std::printf("warning   %s\n", warning.c_str());
    std::printf("photos\n");
    for (size_t i = 0; i < model.images.size(); ++i) {
      const Image& image = model.images[i];
      const glm::dvec3 c = image.CenterInWorld();
      std::printf("  %-24s camera %u  centre [%.6g %.6g %.6g]  %zu points2D  %s", image.name.c_str(),
                  image.camera_id, c.x, c.y, c.z, image.points2D.size(), StateName(files[i].state));
      if (!project.MaskPath(image).empty()) std::printf("  mask");
      if (coverage[i] >= 0.0) std::printf("  proxy covers %.1f%%", 100.0 * coverage[i]);
      std::printf("\n");
    }
  }
  for (const std::string& problem : problems) std::fprintf(stderr, "vdtm: error: %s\n", problem.c_str());
  if (!problems.empty()) {
    std::fprintf(stderr, "vdtm: error: %zu problem%s: the project is not usable\n", problems.size(),
                 problems.size() == 1 ? "" : "s");
    return 1;
  }
  return 0;
}

}  // namespace

void RegisterInfo(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* command = app.add_subcommand(
      "info", "Load and validate a project; print cameras, images, masks, mesh, bounds and coverage");
  AddProjectFlags(command, &options->project);
  command->add_flag("--json", options->json, "Print the report as JSON");
  AddSourceFlags(command, &options->sources);
  AddMeshFlags(command, &options->mesh);
  command->add_option("--coverage-resolution", options->coverage_resolution,
                      "Larger side, in pixels, of the rasterisation that measures proxy coverage")
      ->check(CLI::Range(16, 8192));
  command->callback([runner, options] { *runner = [options] { return RunInfo(*options); }; });
}

}  // namespace vdtm::cli
