// `vdtm render PROJECT --view NAME [-o OUT] [options]`: one novel view by view-dependent
// texture mapping (render/renderer.h).
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "cli/commands.h"
#include "cli/mesh_flags.h"
#include "cli/project_flags.h"
#include "cli/render_flags.h"
#include "cli/source_flags.h"
#include "core/error.h"
#include "core/memory_budget.h"
#include "core/stopwatch.h"
#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "render_io/layers.h"
#include "render/camera_view.h"
#include "render_io/project_render.h"

namespace vdtm::cli {
namespace {

struct RenderCommandOptions {
  ProjectOptions project;
  std::string view;
  std::filesystem::path views_dir;
  std::filesystem::path output;
  std::filesystem::path layers_dir;
  bool leave_out = false;
  std::string size;
  double scale = 1.0;
  RenderFlags flags;
  SourceFlags sources;
  MeshFlags mesh;
};

// The frame to -o over its background, and its layers to --layers if asked.
void WriteRenderOutputs(const RenderCommandOptions& options, const RenderOptions& render_options,
                        const ViewRender& frame, const std::vector<std::string>& names) {
  // With a background the image is opaque (RGB); transparent keeps the alpha of the coverage.
  WriteImageLinear(options.output,
                   OverBackground(frame.rgba, options.flags.ResolveBackground(), frame.environment));
  if (!options.layers_dir.empty()) {
    WriteRenderLayers(options.layers_dir, frame.result, names, render_options.k);
  }
}

// The command's summary line: the frame, its coverage and the times (`stopwatch`: the total).
void PrintRenderSummary(const std::filesystem::path& output, int width, int height,
                        size_t photos, const RenderResult& result, double load_seconds,
                        double render_seconds, const Stopwatch& stopwatch) {
  size_t covered = 0, holes = 0, filled = 0;
  for (PixelState s : result.state) {
    covered += s != PixelState::kEmpty;
    holes += s == PixelState::kHole;
    filled += s == PixelState::kFilled;
  }
  std::printf("%s: %dx%d from %zu photos; proxy covers %.1f%% of the frame, %.2f%% filled, "
              "%.2f%% left empty; sources %.2f s, frame %.3f s, total %.2f s\n",
              output.string().c_str(), width, height, photos,
              100.0 * covered / result.state.size(),
              covered ? 100.0 * filled / covered : 0.0, covered ? 100.0 * holes / covered : 0.0,
              load_seconds, render_seconds, stopwatch.Seconds());
}

int RunRender(RenderCommandOptions& options) {
  const Stopwatch stopwatch;
  const RenderOptions render_options = options.flags.Resolve();

  Project project = LoadProjectWithMesh(options.project);

  // The viewpoint: from --views DIR (e.g. truth/heldout/sparse/0) or the project's model.
  Reconstruction views_model;
  const Reconstruction* views = &project.model;
  std::string views_where = project.paths.sparse_dir.string();
  if (!options.views_dir.empty()) {
    views_model = ReadReconstruction(options.views_dir);
    views_model.RebuildIndex();
    views = &views_model;
    views_where = options.views_dir.string();
  }
  const Image* view = views->FindImageByName(options.view);
  if (view == nullptr) {
    throw InputError(views_where, "no image named '" + options.view + "' in this model");
  }
  const Camera& camera = views->CameraOf(*view);

  int width = static_cast<int>(camera.width), height = static_cast<int>(camera.height);
  if (!options.size.empty()) {
    ParseSize(options.size, "--size", &width, &height);
  } else if (options.scale != 1.0) {
    width = std::max(1, static_cast<int>(std::lround(width * options.scale)));
    height = std::max(1, static_cast<int>(std::lround(height * options.scale)));
  }
  CheckFrameFitsInMemory(width, height, render_options.supersample, options.size.empty() ? "--scale" : "--size");
  if (options.output.empty()) {
    options.output = std::filesystem::path(options.view).stem().string() + "_vdtm.png";
  }
  OutputPolicy outputs = ProjectInputs(project.paths);
  outputs.AddInput(options.views_dir, "views model folder");
  // The layers first: their folder is the command's, so -o may not land among them.
  if (!options.layers_dir.empty()) outputs.CheckFolder(options.layers_dir, "--layers");
  outputs.CheckFile(options.output, "-o");

  const ProxyDetailReport detail = ReduceProjectMesh(&project, options.mesh, &options.sources);
  Renderer renderer(*project.mesh, render_options,
                    options.sources.Resolve(project, width, height, render_options.supersample));
  std::vector<std::string> exclude;
  if (options.leave_out) exclude.push_back(options.view);
  const Stopwatch load_stopwatch;
  const PrepareReport prepared = AddProjectSources(project, exclude, &renderer);
  const std::vector<std::string>& names = prepared.names;
  if (names.empty()) throw InputError(views_where, "no source photographs left to render from");
  const double load_seconds = load_stopwatch.Seconds();

  const Stopwatch render_stopwatch;
  const ViewRender frame = RenderCameraView(renderer, camera, view->cam_from_world, width, height);
  const double render_seconds = render_stopwatch.Seconds();

  WriteRenderOutputs(options, render_options, frame, names);
  PrintRenderSummary(options.output, width, height, names.size(), frame.result, load_seconds,
                     render_seconds, stopwatch);
  std::printf("%s\n", DescribeSources(prepared, renderer.store()).c_str());
  PrintProxyDetail(project, detail);
  if (frame.result.dropped_for_budget > 0) {
    std::fprintf(stderr, "vdtm: warning: %d photos preselection kept were left out to fit "
                         "--memory-budget; raise it for the full blend\n",
                 frame.result.dropped_for_budget);
  }
  return 0;
}

}  // namespace

void CheckFrameFitsInMemory(int width, int height, int supersample, const std::string& flag) {
  // Peak memory per output pixel of one frame, measured with /usr/bin/time on the synthetic
  // capture: 221 MB at 1024x1024, 1.43 GB at 4096x4096, so about 80 bytes per pixel (G-buffer,
  // weights, colour, layers) above the sources; rounded up to 96 for other meshes.
  constexpr uint64_t kBytesPerPixel = 96;
  const uint64_t samples = static_cast<uint64_t>(width) * static_cast<uint64_t>(height) *
                           static_cast<uint64_t>(supersample) * static_cast<uint64_t>(supersample);
  CheckFitsInMemory(kBytesPerPixel * samples, flag,
                    "a " + std::to_string(width) + "x" + std::to_string(height) + " frame" +
                        (supersample > 1 ? " supersampled " + std::to_string(supersample) + "x" : ""));
}

void RegisterRender(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<RenderCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "render", "Render one view by view-dependent texture mapping from the photos and the proxy");
  AddProjectFlags(command, &options->project);
  command->add_option("--view", options->view, "Image NAME whose pose and intrinsics to render")
      ->required();
  command->add_option("--views", options->views_dir,
                      "COLMAP model holding the view (e.g. truth/heldout/sparse/0); default the "
                      "project's model");
  command->add_option("-o,--output", options->output,
                      "Output image: .png (8-bit sRGB + alpha) or .exr (linear float + alpha); "
                      "default <view stem>_vdtm.png");
  command->add_flag("--leave-out", options->leave_out,
                    "Drop photo NAME from the sources (predict a photo from the others)");
  auto* size = command->add_option("--size", options->size, "Output size WxH (default the camera's)");
  command->add_option("--scale", options->scale, "Output size as a factor of the camera's")
      ->check(CLI::Range(0.01, 16.0))
      ->excludes(size);
  AddRenderFlags(command, &options->flags);
  AddSourceFlags(command, &options->sources);
  AddMeshFlags(command, &options->mesh);
  command->add_option("--layers", options->layers_dir,
                      "Also write diagnostic layers (weights, top photo + legend, photo count, "
                      "holes) into this folder");
  command->callback([runner, options] { *runner = [options] { return RunRender(*options); }; });
}

}  // namespace vdtm::cli
