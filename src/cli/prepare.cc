// `vdtm prepare PROJECT [--cache DIR] [options]`: prepares every photo of a project into the
// source cache (render/source_cache.h) once, so that renders, evals and every shard of a
// fly-around on a shared filesystem only read it: the first step of a sharded or Slurm render.
#include <algorithm>
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli/mesh_flags.h"
#include "cli/project_flags.h"
#include "cli/render_flags.h"
#include "cli/source_flags.h"
#include "core/error.h"
#include "render_io/project_render.h"

namespace vdtm::cli {
namespace {

struct PrepareCommandOptions {
  ProjectOptions project;
  RenderFlags render;
  SourceFlags sources;
  MeshFlags mesh;
};

int RunPrepare(PrepareCommandOptions& options) {
  const RenderOptions render_options = options.render.Resolve();
  Project project = LoadProjectWithMesh(options.project);
  if (options.sources.cache == "none") {
    throw InputError("--cache", "prepare fills a cache folder; `none` would discard it at exit");
  }
  const ProxyDetailReport detail = ReduceProjectMesh(&project, options.mesh, &options.sources);
  // Preparation holds no frame: the whole budget goes to the sources being prepared.
  Renderer renderer(*project.mesh, render_options, options.sources.Resolve(project, 1, 1, 1));
  const PrepareReport report = AddProjectSources(project, {}, &renderer);
  if (report.names.empty()) {
    throw InputError(project.paths.sparse_dir.string(), "no registered photographs to prepare");
  }
  const CacheUsage usage = MeasureCache(renderer.store().options().cache_dir);
  std::printf("%s\n", DescribeSources(report, renderer.store()).c_str());
  std::printf("prepared %zu of %zu photos (%.1f MP) in %.2f s (%.1f ms per MP); cache %s holds %zu "
              "sources, %s\n",
              report.prepared, report.names.size(), report.megapixels, report.seconds,
              report.megapixels > 0.0 ? 1000.0 * report.seconds / report.megapixels : 0.0,
              renderer.store().options().cache_dir.string().c_str(), usage.files,
              FormatBytes(usage.bytes).c_str());
  if (render_options.exposure) {
    const ExposureEstimate& e = report.exposure;
    float lo = 1.0f, hi = 1.0f;
    for (const glm::vec3& g : e.gains) {
      lo = std::min({lo, g.r, g.g, g.b});
      hi = std::max({hi, g.r, g.g, g.b});
    }
    std::printf("exposure: %s, gains %.3f..%.3f (geometric mean 1), %zu photo pairs, %zu sample "
                "pairs, %.3f s\n",
                e.from_cache ? "read from the cache" : "estimated", lo, hi, e.pairs, e.samples,
                e.seconds);
  }
  PrintProxyDetail(project, detail);
  return 0;
}

}  // namespace

void RegisterPrepare(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<PrepareCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "prepare", "Prepare every photo into the source cache once (before sharded renders)");
  AddProjectFlags(command, &options->project);
  AddRenderFlags(command, &options->render);
  AddSourceFlags(command, &options->sources);
  AddMeshFlags(command, &options->mesh);
  command->callback([runner, options] { *runner = [options] { return RunPrepare(*options); }; });
}

}  // namespace vdtm::cli
