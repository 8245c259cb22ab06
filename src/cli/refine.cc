// `vdtm refine PROJECT -o OUT_SPARSE_DIR [options]`: Ceres pose refinement (refine/refine.h).
// Writes the refined COLMAP model, in the input's format, into a new folder; prints a report and,
// with --json, writes it as JSON.
#include "refine/refine_project.h"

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
  if (options.refine.align_mesh && !project.mesh) {
    throw InputError(options.project.project_dir.string(), "--align-mesh needs a proxy mesh");
  }

  Reconstruction refined;
  TriangleMesh aligned;
  // --memory-budget is read only when the photos are loaded.
  const size_t budget = RefineUsesPhotos(project, options.refine) ? options.sources.Budget() : 0;
  const RefineReport report = RefineProject(project, options.refine, budget, &refined, &aligned);
  WriteReconstruction(refined, out, project.format);
  if (report.mesh_aligned) WritePly(out / "aligned_proxy.ply", aligned);
  const nlohmann::json json = RefineReportJson(report, out);
  if (!options.json.empty()) {
    WriteFileAtomically(options.json,
                        [&](std::ostream& stream) { stream << json.dump(2) << "\n"; });
  }
  if (!options.quiet) WriteRefineReportText(report, out, stdout);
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
