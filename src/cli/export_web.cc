// `vdtm export-web PROJECT OUT_DIR [options]`: a static site that renders the project by
// view-dependent texture mapping in the browser (web/export_web.h).
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "cli/commands.h"
#include "cli/project_flags.h"
#include "cli/render_flags.h"
#include "core/error.h"
#include "core/memory_budget.h"
#include "web/export_web.h"

namespace vdtm::cli {
namespace {

struct ExportWebCommandOptions {
  ProjectOptions project;
  std::filesystem::path out_dir;
  WebExportOptions web;
  std::string budget = "60M";
  RenderFlags flags;
  bool serve = false;
  int port = 8000;
};

int RunExportWeb(ExportWebCommandOptions& options) {
  options.web.render = options.flags.Resolve();
  options.web.budget_bytes = ParseByteSize(options.budget, "--budget");
  std::string why;
  if (!options.web.Validate(&why)) throw InputError("export-web", why);
  Project project = LoadProjectWithMesh(options.project);
  ProjectInputs(project.paths).CheckFolder(options.out_dir, "OUT_DIR");
  const WebExportReport report = ExportWebSite(project, options.out_dir, options.web);
  std::printf("%s: %d photos at up to %dx%d, %.1f MB in %.2f s\n", options.out_dir.string().c_str(),
              report.photos, report.photo_width, report.photo_height, report.bytes / 1e6,
              report.seconds);
  const std::string dir = options.out_dir.string();
  std::printf("open it: chromium --allow-file-access-from-files %s/index.html\n", dir.c_str());
  std::printf("or serve it: python3 -m http.server %d --directory %s  (then http://localhost:%d/)\n",
              options.port, dir.c_str(), options.port);
  if (options.serve) {
    std::fflush(stdout);
    const std::string command = "python3 -m http.server " + std::to_string(options.port) +
                                " --bind 127.0.0.1 --directory '" + dir + "'";
    return std::system(command.c_str()) == 0 ? 0 : 1;
  }
  return 0;
}

}  // namespace

void RegisterExportWeb(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<ExportWebCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "export-web", "Write a static web site that renders the project by view-dependent texture "
                    "mapping in the browser (WebGL2)");
  AddProjectFlags(command, &options->project);
  command->add_option("out_dir", options->out_dir, "Folder for the site (index.html, ...)")->required();
  command->add_option("--photo-size", options->web.photo_size,
                      "Longest side of the exported photos in pixels (default: the largest that "
                      "fits --budget)");
  command->add_option("--budget", options->budget, "Size budget of the whole site (default 60M)");
  command->add_option("--jpeg-quality", options->web.jpeg_quality, "JPEG quality 1..100 (default 90)")
      ->check(CLI::Range(1, 100));
  AddBlendFlags(command, &options->flags);
  command->add_flag("--serve", options->serve,
                    "Then serve the site on 127.0.0.1 with python3 -m http.server until stopped");
  command->add_option("--port", options->port, "Port for --serve (default 8000)")->check(CLI::Range(1, 65535));
  command->callback([runner, options] { *runner = [options] { return RunExportWeb(*options); }; });
}

}  // namespace vdtm::cli
