// `vdtm info PROJECT`: load and validate everything, print what is there.
// The report is the library's (inspect/project_info.h); this file resolves the flags and prints.
#include <cstdio>
#include <iostream>

#include "cli/commands.h"
#include "cli/mesh_flags.h"
#include "cli/project_flags.h"
#include "cli/source_flags.h"
#include "inspect/project_info.h"

namespace vdtm::cli {
namespace {

struct InfoOptions {
  ProjectOptions project;
  bool json = false;
  int coverage_resolution = 256;
  SourceFlags sources;
  MeshFlags mesh;
};

int RunInfo(InfoOptions& options) {
  const Project project = LoadProject(options.project);
  ProjectInfoOptions info_options;
  info_options.project_dir = options.project.project_dir;
  info_options.coverage_resolution = options.coverage_resolution;
  info_options.mesh_detail = options.mesh.Resolve();
  if (project.mesh) info_options.prepared_cache_dir = options.sources.PreparedCacheDir(project);
  info_options.memory_budget = options.sources.Budget();
  info_options.memory_budget_given = !options.sources.memory_budget.empty();
  info_options.cache_dir = options.sources.CacheDir();
  info_options.cache_limit = options.sources.CacheLimit(info_options.cache_dir);
  const ProjectInfo info = ComputeProjectInfo(project, info_options);

  if (options.json) {
    std::cout << ProjectInfoJson(project, info).dump(2) << "\n";
  } else {
    WriteProjectInfoText(project, info, stdout);
  }
  const std::vector<std::string>& problems = info.problems;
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
