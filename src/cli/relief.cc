// `vdtm relief PROJECT -o refined.ply`: model-based stereo refines the proxy from the photographs
// (relief/relief.h) and writes the refined proxy, in the same frame, as a PLY.
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli/project_flags.h"
#include "cli/source_flags.h"
#include "core/error.h"
#include "importers/mesh/mesh_io.h"
#include "relief/relief.h"
#include "relief/surface_error.h"

namespace vdtm::cli {
namespace {

struct ReliefCommandOptions {
  ProjectOptions project;
  std::filesystem::path output;
  std::filesystem::path truth;
  SourceFlags sources;
  ReliefOptions relief;
};

int RunRelief(ReliefCommandOptions& options) {
  options.relief.memory_budget = options.sources.Budget();
  std::string why;
  if (!options.relief.Validate(&why)) throw InputError("options", why);
  const Project project = LoadProjectWithMesh(options.project);
  OutputPolicy outputs = ProjectInputs(project.paths);
  if (!options.truth.empty()) outputs.AddInput(options.truth, "--truth mesh");
  outputs.CheckFile(options.output, "-o");
  std::optional<TriangleMesh> truth;
  if (!options.truth.empty()) truth = ReadMesh(options.truth);
  // Votes beyond the budget spill beside the output (relief/relief_votes.h).
  options.relief.scratch_dir = std::filesystem::absolute(options.output).parent_path();
  const ReliefResult result = RefineProxyRelief(project, options.relief);
  WritePly(options.output, result.mesh);
  std::printf("%s\nwrote     %s\n", result.report.Describe().c_str(), options.output.string().c_str());
  if (truth) {
    const SurfaceErrorTable table = CompareWithTruth(project, *truth, {&*project.mesh, &result.mesh});
    std::printf("%s", table.Describe({"proxy", "refined"}).c_str());
  }
  return 0;
}

}  // namespace

void RegisterRelief(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<ReliefCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "relief", "Refine the proxy from the photographs by model-based stereo (thesis ch. 7): the relief the "
                "proxy lacks, where the photos agree");
  AddProjectFlags(command, &options->project);
  command->add_option("-o,--output", options->output, "The refined proxy (PLY)")->required();
  ReliefOptions& r = options->relief;
  command->add_option("--stereo-size", r.stereo_size,
                      "Largest side of the finest level searched, pixels (the photos are halved until they fit)")
      ->capture_default_str();
  command->add_option("--levels", r.levels, "Pyramid levels searched, coarse to fine")->capture_default_str();
  command->add_option("--neighbours", r.neighbours, "Photos compared with each key photo")->capture_default_str();
  command->add_option("--band", r.band,
                      "Depth band searched, |ln(z / z_proxy)|; 0 = from the sparse points' distance to the proxy")
      ->capture_default_str();
  command->add_option("--window", r.search.window, "NCC window, pixels (odd)")->capture_default_str();
  command->add_option("--min-ncc", r.search.min_ncc, "Correlation an answer needs")->capture_default_str();
  command->add_option("--texture-floor", r.search.texture_floor,
                      "Grey standard deviation (0..1) a window needs to be matched at all")
      ->capture_default_str();
  command->add_option("--prior", r.search.prior,
                      "Cost of the band's edge relative to the proxy, NCC units (keeps the proxy where the "
                      "photos are ambiguous)")
      ->capture_default_str();
  command->add_option("--min-views", r.fusion.min_views, "Photos that must agree on a vertex's height")
      ->capture_default_str();
  command->add_option("--edge-pixels", r.edge_pixels,
                      "Resampled edge length, in pixels of the finest level where the photos see closest")
      ->capture_default_str();
  command->add_option("--max-faces", r.max_faces, "Faces of the resampled proxy, at most")->capture_default_str();
  command->add_option("--truth", options->truth,
                      "A true mesh (vdtm synth's truth/scene.ply): report the depth error of the proxy and of "
                      "the refined proxy against it");
  AddMemoryBudgetFlag(command, &options->sources);
  command->callback([runner, options] { *runner = [options] { return RunRelief(*options); }; });
}

}  // namespace vdtm::cli
