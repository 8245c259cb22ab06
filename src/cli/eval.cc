// `vdtm eval PROJECT (--views DIR | --leave-one-out) [-o REPORT_DIR] [options]`: scores renders
// against held-out photographs or each photo left out in turn (eval/evaluation.h), and writes
// the report (eval/report.h).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli/commands.h"
#include "cli/mesh_flags.h"
#include "cli/project_flags.h"
#include "cli/render_flags.h"
#include "cli/source_flags.h"
#include "core/error.h"
#include "eval/evaluation.h"
#include "eval/report.h"

namespace vdtm::cli {
namespace {

struct EvalCommandOptions {
  ProjectOptions project;
  ViewFlags views;
  bool leave_one_out = false;
  std::filesystem::path output = "eval";
  RenderFlags flags;
  SourceFlags sources;
  MeshFlags mesh;
};

int RunEval(EvalCommandOptions& options) {
  if (options.views.views_dir.empty() && !options.leave_one_out) {
    throw InputError("eval", "nothing to score against: give --views DIR (held-out views) or "
                             "--leave-one-out");
  }
  const RenderOptions render_options = options.flags.Resolve();
  ScoringInputs(options.project, options.views).CheckFolder(options.output, "-o");
  Project project = LoadProjectWithMesh(options.project);
  const ProxyDetailReport detail = ReduceProjectMesh(&project, options.mesh, &options.sources);
  const EvalViewSet views = LoadScoredViews(options.views, project, 0);
  int width = 1, height = 1;
  for (const EvalView& view : views.views) {
    if (static_cast<size_t>(view.width) * view.height > static_cast<size_t>(width) * height) {
      width = view.width;
      height = view.height;
    }
  }
  PrepareReport sources;
  const PreparedRenderer prepared = PrepareProjectRenderer(
      project, render_options,
      options.sources.Resolve(project, width, height, render_options.supersample), &sources);
  if (prepared.names.empty()) {
    throw InputError(project.paths.sparse_dir.string(), "no source photographs to render from");
  }
  const EvalReport report = Evaluate(prepared, views);
  WriteEvalReport(options.output, report, prepared, views);

  WriteEvalMarkdown(std::cout, report);
  std::cout.flush();
  std::printf("\n%s: %zu views from %zu photos (sources prepared in %.0f ms); report in %s\n",
              report.kind.c_str(), report.views.size(), report.sources, report.prepare_ms,
              options.output.string().c_str());
  std::printf("%s\n", DescribeSources(sources, prepared.renderer->store()).c_str());
  PrintProxyDetail(project, detail);
  return 0;
}

}  // namespace

EvalViewSet LoadScoredViews(const ViewFlags& flags, const Project& project, size_t sample) {
  EvalSize size;
  if (!flags.size.empty()) {
    ParseSize(flags.size, "--size", &size.width, &size.height);
    CheckFrameFitsInMemory(size.width, size.height, 1, "--size");
  }
  size.scale = flags.scale;
  return flags.views_dir.empty() ? LoadLeaveOneOutViews(project, size, sample)
                                 : LoadHeldOutViews(flags.views_dir, flags.views_images, size);
}

OutputPolicy ScoringInputs(const ProjectOptions& project, const ViewFlags& flags) {
  OutputPolicy policy = ProjectInputs(ResolveProjectPaths(project));
  if (!flags.views_dir.empty()) {
    const ProjectPaths views = ResolveProjectPaths(HeldOutProject(flags.views_dir, flags.views_images));
    policy.AddInput(views.sparse_dir, "views model folder");
    policy.AddInput(views.images_dir, "views photos folder");
    policy.AddInput(views.masks_dir, "views masks folder");
  }
  return policy;
}

Project LoadProjectWithMesh(const ProjectOptions& options, const std::string& remedy) {
  Project project = LoadProject(options);
  if (!project.mesh) {
    throw InputError(options.project_dir.string(),
                     "no proxy mesh (proxy.ply, proxy.obj, meshed-poisson.ply or meshed-delaunay.ply, or --mesh)" + remedy);
  }
  return project;
}

CLI::Option* AddViewFlags(CLI::App* command, ViewFlags* flags, const std::string& views_help) {
  CLI::Option* views = command->add_option(
      "--views", flags->views_dir,
      views_help + "; their photographs are read from the workspace it sits in (images/, masks/)");
  command->add_option("--views-images", flags->views_images,
                      "Folder of the held-out photographs (default beside the --views model)");
  CLI::Option* size = command->add_option(
      "--size", flags->size, "Score at WxH (the truth is resized; default the camera's size)");
  command->add_option("--scale", flags->scale, "Score at this factor of the camera's size")
      ->check(CLI::Range(0.01, 16.0))
      ->excludes(size);
  return views;
}

void RegisterEval(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<EvalCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "eval", "Score renders against held-out photographs (--views) or each photo predicted "
              "from the others (--leave-one-out): PSNR/SSIM over all and over covered pixels");
  AddProjectFlags(command, &options->project);
  CLI::Option* views = AddViewFlags(command, &options->views,
                                    "COLMAP model of the held-out views (e.g. "
                                    "truth/heldout/sparse/0)");
  command->add_flag("--leave-one-out", options->leave_one_out,
                    "Predict every photo of the project from all the others")
      ->excludes(views);
  command->add_option("-o,--output", options->output,
                      "Report folder: eval.csv, eval.json, eval.md, best_*.png, worst_*.png")
      ->capture_default_str();
  AddRenderFlags(command, &options->flags);
  AddSourceFlags(command, &options->sources);
  AddMeshFlags(command, &options->mesh);
  command->callback([runner, options] { *runner = [options] { return RunEval(*options); }; });
}

}  // namespace vdtm::cli
