// `vdtm refine PROJECT -o OUT_SPARSE_DIR [options]`: Ceres pose refinement (refine/refine.h).
// Writes the refined COLMAP model, in the input's format, into a new folder; prints a report and,
// with --json, writes it as JSON.
#include "refine/refine.h"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/project_flags.h"
#include "cli/source_flags.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "importers/colmap/colmap_io.h"
#include "importers/mesh/mesh_io.h"
#include "render/project_render.h"

namespace vdtm::cli {
namespace {

namespace fs = std::filesystem;

struct RefineCommandOptions {
  ProjectOptions project;
  fs::path output;
  fs::path json;
  std::string free = "poses";
  bool quiet = false;
  SourceFlags sources;  // --memory-budget only: refine prepares no cached sources
  RefineOptions refine;
};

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

nlohmann::json ReportJson(const RefineReport& report, const fs::path& output) {
  nlohmann::json cameras = nlohmann::json::array();
  for (const RefineCameraChange& c : report.cameras) {
    cameras.push_back({{"name", c.name},
                       {"image_id", c.image_id},
                       {"fixed", c.fixed},
                       {"fixed_reason", c.fixed_reason},
                       {"point_observations", c.point_observations},
                       {"photometric_observations", c.photometric_observations},
                       {"rotation_change_deg", c.rotation_deg},
                       {"centre_change", c.centre_shift},
                       {"centre_change_fraction", c.centre_shift_fraction}});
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

void PrintReport(const RefineReport& report, const fs::path& output) {
  std::printf("refined   %s (%s freed)\n", output.string().c_str(),
              RefineFreedomName(report.freedom));
  for (const RefineTrial& t : report.trials) {
    std::printf(
        "  level %-14s held-out photometric robust %.4e (RMS %.5f), reprojection RMS %.3f px",
        RefineFreedomName(t.freedom), t.heldout_robust, t.heldout_rms, t.reprojection_rms_pixels);
    if (&t != &report.trials.front()) {
      std::printf(", improvement %+.1f%% photometric, %+.1f%% reprojection", 100.0 * t.improvement,
                  100.0 * t.reprojection_improvement);
    }
    std::printf("%s\n", t.kept ? "  (kept)" : "");
  }
  for (const std::string& line : report.freed_parameters) std::printf("  freed %s\n", line.c_str());
  std::printf("gauge     %s\n", report.gauge.c_str());
  if (report.datum_points > 0) {
    std::printf("datum     %zu points, median distance from the input's %.4g (%.2e of the scene)\n",
                report.datum_points, report.datum_median_residual,
                report.datum_median_residual / report.scene_size);
  }
  if (report.points.count > 0) {
    const RefinePointChange& p = report.points;
    std::printf("points    %zu moved: median %.4g, 95th percentile %.4g, largest %.4g (%.2e, %.2e, "
                "%.2e of the scene)\n",
                p.count, p.median, p.p95, p.max, p.median_fraction, p.p95_fraction, p.max_fraction);
  }
  if (report.mesh_aligned) {
    std::printf("mesh      aligned: scale %.6f, median point-to-proxy distance %.4g -> %.4g\n",
                report.aligned_from_mesh.scale, report.mesh_distance_before,
                report.mesh_distance_after);
  }
  std::printf("samples   %zu on the proxy (%zu held out)\n", report.samples,
              report.heldout_samples);
  const RefineResiduals& b = report.before;
  const RefineResiduals& a = report.after;
  std::printf("residuals reprojection RMS %.3f -> %.3f px (median %.3f -> %.3f, %zu obs)\n",
              b.reprojection_rms_pixels, a.reprojection_rms_pixels, b.reprojection_median_pixels,
              a.reprojection_median_pixels, a.reprojection_count);
  std::printf("          photometric RMS %.5f -> %.5f, held-out %.5f -> %.5f (grey levels)\n",
              b.photometric_rms, a.photometric_rms, b.heldout_rms, a.heldout_rms);
  std::printf("cameras   %-24s %10s %12s %10s %8s\n", "name", "rot. deg", "centre", "fraction",
              "points");
  for (const RefineCameraChange& c : report.cameras) {
    std::printf("          %-24s %10.4f %12.5g %10.2e %8d%s\n", c.name.c_str(), c.rotation_deg,
                c.centre_shift, c.centre_shift_fraction, c.point_observations,
                c.fixed ? ("  fixed: " + c.fixed_reason).c_str() : "");
  }
  for (const RefineStage& s : report.stages) {
    std::printf(
        "solve     %-34s %3d iterations, cost %.4g -> %.4g, %d residual blocks, %.2f s "
        "(Jacobians %.2f s, linear solver %.2f s)\n",
        s.label.c_str(), s.iterations, s.initial_cost, s.final_cost, s.residual_blocks, s.seconds,
        s.jacobian_seconds, s.linear_solver_seconds);
  }
  for (const std::string& w : report.warnings) std::printf("warning   %s\n", w.c_str());
  std::printf("time      %.2f s\n", report.seconds);
}

int RunRefine(RefineCommandOptions& options) {
  if (options.free == "auto") {
    options.refine.auto_freedom = true;
  } else if (options.free == "focal") {
    options.refine.freedom = RefineFreedom::kPosesFocal;
  } else if (options.free == "all") {
    options.refine.freedom = RefineFreedom::kAllIntrinsics;
  }
  std::string why;
  if (!options.refine.Validate(&why)) throw InputError("options", why);

  const Project project = LoadProject(options.project);
  const std::string unrefinable = RefineInputProblem(project.model);
  if (!unrefinable.empty()) throw InputError(project.paths.sparse_dir.string(), unrefinable);
  const fs::path& out = options.output;
  OutputPolicy outputs = ProjectInputs(project.paths);
  outputs.CheckFolder(out, "-o");
  if (!options.json.empty()) outputs.CheckFile(options.json, "--json");
  std::error_code error;
  if (fs::exists(out, error) && !(fs::is_directory(out, error) && fs::is_empty(out, error))) {
    throw InputError(out.string(), "exists and is not an empty folder: choose a new output folder");
  }
  const bool photometric = options.refine.photometric_weight > 0.0 && project.mesh.has_value();
  if (options.refine.align_mesh && !project.mesh) {
    throw InputError(options.project.project_dir.string(), "--align-mesh needs a proxy mesh");
  }

  // The photos through the project's one loader (8-bit sRGB with their validity from masks and
  // pure blue, loaded in parallel; render/project_render.h), after checking that they and what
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
    const size_t budget = options.sources.Budget();
    if (need > budget) {
      throw InputError("--memory-budget",
                       "the photometric term needs " + FormatBytes(need) + " for " +
                           std::to_string(project.model.images.size()) + " photos (" +
                           std::to_string(pixels / 1000000) + " MP in all: photos, grey pyramids and "
                           "visibility maps), but the budget is " + FormatBytes(budget) +
                           ": raise --memory-budget, or refine on the sparse points alone "
                           "(--photometric-weight 0)");
    }
    CheckFitsInMemory(need, "--memory-budget", "refining " +
                                                   std::to_string(project.model.images.size()) +
                                                   " photos photometrically");
    loaded = LoadProjectPhotos(project, {});
  }
  std::vector<RefinePhoto> photos(loaded.size());
  for (size_t i = 0; i < photos.size(); ++i) photos[i] = {&loaded[i].photo, &loaded[i].validity};

  Reconstruction refined;
  TriangleMesh aligned;
  const RefineReport report =
      RefineReconstruction(project.model, project.mesh ? &*project.mesh : nullptr, photos,
                           options.refine, &refined, &aligned);
  WriteReconstruction(refined, out, project.format);
  if (report.mesh_aligned) WritePly(out / "aligned_proxy.ply", aligned);
  const nlohmann::json json = ReportJson(report, out);
  if (!options.json.empty()) {
    WriteFileAtomically(options.json,
                        [&](std::ostream& stream) { stream << json.dump(2) << "\n"; });
  }
  if (!options.quiet) PrintReport(report, out);
  return 0;
}

}  // namespace

void RegisterRefine(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<RefineCommandOptions>();
  RefineOptions& r = options->refine;
  CLI::App* command = app.add_subcommand(
      "refine",
      "Refine the camera poses (Ceres: sparse-point reprojection + photometric agreement "
      "on the proxy) and write the model to a new folder");
  AddProjectFlags(command, &options->project);
  command
      ->add_option(
          "-o,--output", options->output,
          "Output model folder (new or empty; never the input's), same format as the input")
      ->required();
  command->add_option("--json", options->json, "Also write the report as JSON to this file");
  command
      ->add_option("--free", options->free,
                   "Parameters freed besides the poses: poses (none), focal, all (every "
                   "intrinsic and distortion parameter), auto (a richer level when it improves the "
                   "held-out photometric error or the reprojection RMS by more than "
                   "--auto-threshold without worsening the held-out photometric error by more)")
      ->check(CLI::IsMember({"poses", "focal", "all", "auto"}))
      ->capture_default_str();
  command
      ->add_option("--auto-threshold", r.auto_threshold,
                   "Relative improvement a richer level must bring (--free auto)")
      ->capture_default_str();
  command->add_flag("--fix-points", r.fix_points,
                    "Hold the sparse points fixed (they define the frame)");
  command->add_flag("--align-mesh", r.align_mesh,
                    "First fit a similarity moving the proxy onto the sparse points (writes "
                    "OUT/aligned_proxy.ply)");
  command
      ->add_option("--photometric-weight", r.photometric_weight,
                   "Photometric term's total weight relative to the reprojection term's, each "
                   "averaged over its residuals (0: sparse points only)")
      ->capture_default_str();
  command
      ->add_option("--reprojection-sigma", r.reprojection_sigma_pixels,
                   "Cauchy loss scale of the reprojection residuals, pixels")
      ->capture_default_str();
  command
      ->add_option("--photometric-sigma", r.photometric_sigma,
                   "Cauchy loss scale of the photometric residuals, grey levels in [0, 1]")
      ->capture_default_str();
  command->add_option("--levels", r.pyramid_levels, "Coarse-to-fine pyramid levels")
      ->capture_default_str();
  command->add_option("--blur", r.blur_sigma_pixels, "Gaussian blur of the finest level, pixels")
      ->capture_default_str();
  command->add_option("--samples", r.max_samples, "Photometric samples on the proxy")
      ->capture_default_str();
  command
      ->add_option("--heldout-fraction", r.heldout_fraction,
                   "Fraction of the samples held out of the fit and scored (--free auto)")
      ->capture_default_str();
  command->add_option("--iterations", r.max_iterations, "Most iterations per Ceres solve")
      ->capture_default_str();
  command
      ->add_option(
          "--min-points", r.min_observations,
          "Sparse-point observations a photo needs for its pose to be freed (or --min-photometric)")
      ->capture_default_str();
  command
      ->add_option("--min-photometric", r.min_photometric,
                   "Photometric observations that also free a photo's pose")
      ->capture_default_str();
  command->add_option("--threads", r.num_threads, "Solver threads (0: all)")->capture_default_str();
  command->add_option("--seed", r.seed, "Seed of the held-out split")->capture_default_str();
  AddMemoryBudgetFlag(command, &options->sources);
  command->add_flag("-q,--quiet", options->quiet, "No report on stdout");
  command->callback([runner, options] { *runner = [options] { return RunRefine(*options); }; });
}

}  // namespace vdtm::cli
