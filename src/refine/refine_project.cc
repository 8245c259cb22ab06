#include "refine/refine_project.h"

#include <string>
#include <vector>

#include "core/error.h"
#include "core/memory_budget.h"
#include "render_io/project_render.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

nlohmann::json ResidualsJson(const RefineResiduals& r) {
  return {{"reprojection_count", r.reprojection_count},
          {"reprojection_rms_px", r.reprojection_rms_pixels},
          {"reprojection_median_px", r.reprojection_median_pixels},
          {"photometric_count", r.photometric_count},
          {"photometric_rms", r.photometric_rms},
          {"heldout_count", r.heldout_count},
          {"heldout_rms", r.heldout_rms},
          {"heldout_robust", r.heldout_robust}};
}

}  // namespace

bool RefineUsesPhotos(const Project& project, const RefineOptions& options) {
  return options.photometric_weight > 0.0 && project.mesh.has_value();
}

RefineReport RefineProject(const Project& project, const RefineOptions& options,
                           size_t memory_budget, Reconstruction* refined, TriangleMesh* aligned) {
  const bool photometric = RefineUsesPhotos(project, options);
  // The photos through the project's one loader (8-bit sRGB with their validity from masks and
  // pure blue, loaded in parallel; render_io/project_render.h), after checking that they and what
  // the refinement builds from them fit in --memory-budget.
  std::vector<ProjectPhoto> loaded;
  if (photometric) {
    size_t pixels = 0;
    for (const Image& image : project.model.images) {
      const Camera& camera = project.model.CameraOf(image);
      pixels += static_cast<size_t>(camera.width) * camera.height;
    }
    const size_t faces = project.mesh->faces.size();
    const size_t need = 4 * pixels + RefineMemoryBytes(pixels, faces) +
                        FrameReserveBytes(faces, project.mesh->vertices.size(), 0, 0, 1);
    const size_t budget = memory_budget;
    if (need > budget) {
      throw InputError("--memory-budget",
                       "the photometric term needs " + FormatBytes(need) + " for " +
                           std::to_string(project.model.images.size()) + " photos (" +
                           std::to_string(pixels / 1000000) +
                           " MP in all: photos, grey pyramids and "
                           "visibility maps), but the budget is " +
                           FormatBytes(budget) +
                           ": raise --memory-budget, or refine on the sparse points alone "
                           "(--photometric-weight 0)");
    }
    CheckFitsInMemory(
        need, "--memory-budget",
        "refining " + std::to_string(project.model.images.size()) + " photos photometrically");
    loaded = LoadProjectPhotos(project, {});
  }
  std::vector<RefinePhoto> photos(loaded.size());
  for (size_t i = 0; i < photos.size(); ++i) photos[i] = {&loaded[i].photo, &loaded[i].validity};

  return RefineReconstruction(project.model, project.mesh ? &*project.mesh : nullptr, photos,
                              options, refined, aligned);
}

nlohmann::json RefineReportJson(const RefineReport& report, const fs::path& output) {
  nlohmann::json cameras = nlohmann::json::array();
  for (const RefineCameraChange& c : report.cameras) {
    cameras.push_back({{"name", c.name},
                       {"image_id", c.image_id},
                       {"fixed", c.fixed},
                       {"fixed_reason", c.fixed_reason},
                       {"point_observations", c.point_observations},
                       {"photometric_observations", c.photometric_observations},
                       {"rotation_change_deg", c.rotation_deg},
                       {"centre_change", c.center_shift},
                       {"centre_change_fraction", c.center_shift_fraction}});
  }
  nlohmann::json trials = nlohmann::json::array();
  for (const RefineTrial& t : report.trials) {
    trials.push_back({{"freedom", RefineFreedomName(t.freedom)},
                      {"heldout_rms", t.heldout_rms},
                      {"heldout_robust", t.heldout_robust},
                      {"reprojection_rms_px", t.reprojection_rms_pixels},
                      {"improvement", t.improvement},
                      {"reprojection_improvement", t.reprojection_improvement},
                      {"kept", t.kept}});
  }
  nlohmann::json stages = nlohmann::json::array();
  for (const RefineStage& s : report.stages) {
    stages.push_back({{"label", s.label},
                      {"iterations", s.iterations},
                      {"initial_cost", s.initial_cost},
                      {"final_cost", s.final_cost},
                      {"termination", s.termination},
                      {"residual_blocks", s.residual_blocks},
                      {"jacobian_seconds", s.jacobian_seconds},
                      {"linear_solver_seconds", s.linear_solver_seconds},
                      {"seconds", s.seconds}});
  }
  nlohmann::json json = {{"output", output.string()},
                         {"freedom", RefineFreedomName(report.freedom)},
                         {"trials", trials},
                         {"freed_parameters", report.freed_parameters},
                         {"gauge", report.gauge},
                         {"datum_points", report.datum_points},
                         {"datum_median_residual", report.datum_median_residual},
                         {"points_moved",
                          {{"count", report.points.count},
                           {"median", report.points.median},
                           {"p95", report.points.p95},
                           {"max", report.points.max},
                           {"median_fraction", report.points.median_fraction},
                           {"p95_fraction", report.points.p95_fraction},
                           {"max_fraction", report.points.max_fraction}}},
                         {"before", ResidualsJson(report.before)},
                         {"after", ResidualsJson(report.after)},
                         {"samples", report.samples},
                         {"heldout_samples", report.heldout_samples},
                         {"scene_size", report.scene_size},
                         {"cameras", cameras},
                         {"stages", stages},
                         {"warnings", report.warnings},
                         {"seconds", report.seconds}};
  if (report.mesh_aligned) {
    const Similarity3d& s = report.aligned_from_mesh;
    json["mesh_alignment"] = {
        {"scale", s.scale},
        {"rotation_wxyz", {s.rotation.w, s.rotation.x, s.rotation.y, s.rotation.z}},
        {"translation", {s.translation.x, s.translation.y, s.translation.z}},
        {"median_distance_before", report.mesh_distance_before},
        {"median_distance_after", report.mesh_distance_after}};
  }
  return json;
}

void WriteRefineReportText(const RefineReport& report, const fs::path& output, std::FILE* out) {
  std::fprintf(out, "refined   %s (%s freed)\n", output.string().c_str(),
               RefineFreedomName(report.freedom));
  for (const RefineTrial& t : report.trials) {
    std::fprintf(
        out, "  level %-14s held-out photometric robust %.4e (RMS %.5f), reprojection RMS %.3f px",
        RefineFreedomName(t.freedom), t.heldout_robust, t.heldout_rms, t.reprojection_rms_pixels);
    if (&t != &report.trials.front()) {
      std::fprintf(out, ", improvement %+.1f%% photometric, %+.1f%% reprojection",
                   100.0 * t.improvement, 100.0 * t.reprojection_improvement);
    }
    std::fprintf(out, "%s\n", t.kept ? "  (kept)" : "");
  }
  for (const std::string& line : report.freed_parameters)
    std::fprintf(out, "  freed %s\n", line.c_str());
  std::fprintf(out, "gauge     %s\n", report.gauge.c_str());
  if (report.datum_points > 0) {
    std::fprintf(
        out, "datum     %zu points, median distance from the input's %.4g (%.2e of the scene)\n",
        report.datum_points, report.datum_median_residual,
        report.datum_median_residual / report.scene_size);
  }
  if (report.points.count > 0) {
    const RefinePointChange& p = report.points;
    std::fprintf(
        out,
        "points    %zu moved: median %.4g, 95th percentile %.4g, largest %.4g (%.2e, %.2e, "
        "%.2e of the scene)\n",
        p.count, p.median, p.p95, p.max, p.median_fraction, p.p95_fraction, p.max_fraction);
  }
  if (report.mesh_aligned) {
    std::fprintf(
        out, "mesh      aligned: scale %.6f, median point-to-proxy distance %.4g -> %.4g\n",
        report.aligned_from_mesh.scale, report.mesh_distance_before, report.mesh_distance_after);
  }
  std::fprintf(out, "samples   %zu on the proxy (%zu held out)\n", report.samples,
               report.heldout_samples);
  const RefineResiduals& b = report.before;
  const RefineResiduals& a = report.after;
  std::fprintf(out, "residuals reprojection RMS %.3f -> %.3f px (median %.3f -> %.3f, %zu obs)\n",
               b.reprojection_rms_pixels, a.reprojection_rms_pixels, b.reprojection_median_pixels,
               a.reprojection_median_pixels, a.reprojection_count);
  std::fprintf(out, "          photometric RMS %.5f -> %.5f, held-out %.5f -> %.5f (grey levels)\n",
               b.photometric_rms, a.photometric_rms, b.heldout_rms, a.heldout_rms);
  std::fprintf(out, "cameras   %-24s %10s %12s %10s %8s\n", "name", "rot. deg", "centre",
               "fraction", "points");
  for (const RefineCameraChange& c : report.cameras) {
    std::fprintf(out, "          %-24s %10.4f %12.5g %10.2e %8d%s\n", c.name.c_str(),
                 c.rotation_deg, c.center_shift, c.center_shift_fraction, c.point_observations,
                 c.fixed ? ("  fixed: " + c.fixed_reason).c_str() : "");
  }
  for (const RefineStage& s : report.stages) {
    std::fprintf(out,
                 "solve     %-34s %3d iterations, cost %.4g -> %.4g, %d residual blocks, %.2f s "
                 "(Jacobians %.2f s, linear solver %.2f s)\n",
                 s.label.c_str(), s.iterations, s.initial_cost, s.final_cost, s.residual_blocks,
                 s.seconds, s.jacobian_seconds, s.linear_solver_seconds);
  }
  for (const std::string& w : report.warnings) std::fprintf(out, "warning   %s\n", w.c_str());
  std::fprintf(out, "time      %.2f s\n", report.seconds);
}

}  // namespace vdtm
