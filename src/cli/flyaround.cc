// `vdtm flyaround PROJECT [-o OUT.mp4]`: render a camera path frame by frame, resumably, and
// encode the frames into an H.264 video.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/mesh_flags.h"
#include "cli/project_flags.h"
#include "cli/render_flags.h"
#include "cli/source_flags.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/stopwatch.h"
#include "path/auto_path.h"
#include "render/view_support.h"
#include "video/flyaround.h"

namespace vdtm::cli {
namespace {

namespace fs = std::filesystem;

struct FlyaroundCommandOptions {
  ProjectOptions project;
  fs::path output;
  fs::path frames_dir;
  std::string path = "auto";
  int frames = 360;
  int preselect_window = kDefaultPhotoSetWindow;
  double fps = 30.0;
  std::string size = "1280x720";
  std::string frames_range;
  std::string shard;
  bool gif = false;
  bool no_encode = false;
  bool overwrite = false;
  bool quiet = false;
  int progress_every = 0;
  RenderFlags render;
  SourceFlags sources;
  MeshFlags mesh;
};

// The render flags that decide the frames' pixels, for the frames folder's manifest, so a
// resumed or sharded render never mixes frames of different renders.
nlohmann::json RenderSettings(const FlyaroundCommandOptions& options) {
  const RenderOptions& r = options.render.render;
  return {{"k", r.k},
          {"fitness", options.render.fitness},
          {"blend", options.render.blend},
          {"feather", r.source.feather_fraction},
          {"depth_scale", r.source.depth_map_scale},
          {"depth_bias", r.depth_bias_pixels},
          {"fill", !options.render.no_fill},
          {"fill_limit", r.fill_limit},
          {"background", options.render.background},
          {"mipmaps", !options.render.no_mipmaps},
          {"source_precision", options.render.source_precision},
          {"weights", options.render.weights},
          {"subdivide", r.subdivide},
          {"preselect", options.render.Resolve().PreselectCap()},
          {"preselect_window", options.preselect_window},
          {"supersample", r.supersample},
          {"exposure", options.render.exposure},
          {"mesh_faces", options.mesh.faces},
          {"mesh_error", options.mesh.error_pixels}};
}

FrameSelection ParseSelection(const FlyaroundCommandOptions& options) {
  FrameSelection selection;
  if (!options.frames_range.empty()) {
    const auto range = ParseFrameRange(options.frames_range);
    if (!range) throw InputError("--frames-range", "expected A:B (B exclusive), got '" + options.frames_range + "'");
    selection.begin = range->first;
    selection.end = range->second;
  }
  if (!options.shard.empty()) {
    const auto shard = ParseShard(options.shard);
    if (!shard) throw InputError("--shard", "expected I/N with 0 <= I < N, got '" + options.shard + "'");
    selection.shard_index = shard->first;
    selection.shard_count = shard->second;
  }
  std::string why;
  if (!selection.Validate(options.frames, &why)) throw InputError("--frames-range", why);
  return selection;
}

// Refuses outputs that would overwrite an input (OutputPolicy).
void CheckOutputs(const FlyaroundCommandOptions& options, const Project& project) {
  OutputPolicy outputs = ProjectInputs(project.paths);
  if (options.path != "auto" && options.path != "orbit" && options.path != "photos") outputs.AddInput(options.path, "camera path file");
  if (!options.no_encode) outputs.CheckFile(options.output, "-o");
  if (!options.no_encode && options.gif) {
    outputs.CheckFile(fs::path(options.output).replace_extension(".gif"), "--gif");
  }
  outputs.CheckFolder(options.frames_dir, "--frames-dir");
}

void PrintSupport(const PathSupport& support, size_t todo) {
  if (support.unsupported.empty()) return;
  std::fprintf(stderr, "vdtm: warning: %zu of %zu frames leave the photos' support (a photo within "
                       "%.0f deg sees less than half of the proxy they show, or they show little "
                       "of it): frames %s; --path auto stays where the photos are\n",
               support.unsupported.size(), todo, SupportOptions{}.max_angle_deg,
               FrameRanges(support.unsupported).c_str());
}

void PrintRendered(const FlyaroundCommandOptions& options, const FlyaroundFrames& frames, double fill_limit) {
  if (frames.rendered == 0) return;
  if (!options.quiet) {
    std::fprintf(stderr, "flyaround: %s\n",
                 DescribeSources(frames.prepared, frames.store_stats, frames.store_options).c_str());
  }
  if (!frames.with_holes.empty() && !options.quiet) {
    std::fprintf(stderr, "flyaround: %zu frames keep holes no photo saw that are too large to "
                         "fill (--fill-limit %.3g of the diagonal), which show the --background: frames %s\n",
                 frames.with_holes.size(), fill_limit, FrameRanges(frames.with_holes).c_str());
  }
  if (frames.over_budget > 0) {
    std::fprintf(stderr, "vdtm: warning: %d of %zu frames blended from fewer photos than preselection "
                         "kept (up to %d left out) to fit --memory-budget %s; raise it for the full "
                         "blend\n",
                 frames.over_budget, frames.rendered, frames.most_dropped,
                 FormatBytes(frames.store_options.budget_bytes).c_str());
  }
}

void Encode(const FlyaroundCommandOptions& options, const FlyaroundOptions& fly, const FlyaroundFrames& frames,
            const EncodeOptions& encode) {
  if (options.no_encode) return;
  if (frames.missing > 0) {
    if (!options.quiet) {
      std::fprintf(stderr, "flyaround: %d frames outside this run's %s are still missing in %s; the "
                           "video is encoded by the run that completes them (or run again without "
                           "--shard/--frames-range)\n",
                   frames.missing, options.shard.empty() ? "--frames-range" : "--shard",
                   options.frames_dir.string().c_str());
    }
    return;
  }
  const Stopwatch encode_stopwatch;
  EncodeFlyaround(fly, options.output, options.gif, encode);
  if (!options.quiet) {
    std::fprintf(stderr, "flyaround: encoded %s (%d frames at %.6g fps) in %.1f s\n",
                 options.output.string().c_str(), options.frames, options.fps, encode_stopwatch.Seconds());
  }
}

int RunFlyaround(FlyaroundCommandOptions& options) {
  const Stopwatch stopwatch;
  FlyaroundOptions fly;
  fly.render = options.render.Resolve();
  ParseSize(options.size, "--size", &fly.width, &fly.height);
  CheckFrameFitsInMemory(fly.width, fly.height, fly.render.supersample, "--size");
  if (options.frames < 1 || options.frames > 1000000) {
    throw InputError("--frames", "expected 1..1000000 frames, got " + std::to_string(options.frames));
  }
  fly.frames = options.frames;
  if (options.preselect_window < 0 || options.preselect_window > 1000) {
    throw InputError("--preselect-window", "expected 0..1000 frames each side, got " +
                                               std::to_string(options.preselect_window));
  }
  fly.preselect_window = options.preselect_window;
  EncodeOptions encode;
  encode.fps = options.fps;
  std::string why;
  if (!encode.Validate(&why)) throw InputError("--fps", why);
  fly.selection = ParseSelection(options);

  Project project = LoadProjectWithMesh(options.project, "; fit one with `vdtm proxy`");
  if (options.output.empty()) {
    fs::path name = fs::absolute(options.project.project_dir).lexically_normal().filename();
    if (name.empty()) name = "vdtm";
    options.output = name.string() + "_flyaround.mp4";
  }
  if (options.frames_dir.empty()) {
    options.frames_dir = options.output.parent_path() / (options.output.stem().string() + "_frames");
  }
  CheckOutputs(options, project);
  // Before the path: an orbit frames the mesh the photos saw, not the skirts of a Poisson mesh.
  const ProxyDetailReport detail = ReduceProjectMesh(&project, options.mesh, &options.sources);
  std::string path_description;
  const std::unique_ptr<CameraPath> path = MakeNamedPath(options.path, project.model, ComputeBoundingBox(*project.mesh),
                                                         &fly.path_identity, &path_description);
  if (!options.quiet && options.path == "auto") {
    std::fprintf(stderr, "flyaround: path auto: %s\n", path_description.c_str());
  }
  fly.frames_dir = options.frames_dir;
  fly.overwrite = options.overwrite;
  fly.background = options.render.ResolveBackground();
  fly.settings = RenderSettings(options);
  fly.store = options.sources.Resolve(project, fly.width, fly.height, fly.render.supersample);

  Progress progress("flyaround", static_cast<int>(fly.selection.Frames(fly.frames).size()), options.quiet,
                    options.progress_every);
  const FlyaroundFrames frames = RenderFlyaroundFrames(project, *path, fly, &progress, PrintSupport);
  PrintRendered(options, frames, fly.render.fill_limit);
  progress.Finish();
  Encode(options, fly, frames, encode);
  if (!options.quiet) {
    std::printf("%zu frames rendered (%zu already there) at %dx%d from %zu photos: prepare %.2f s, "
                "%.1f ms/frame, total %.1f s\n",
                frames.rendered, frames.selected - frames.rendered, fly.width, fly.height,
                frames.prepared.names.size(), frames.prepare_seconds,
                frames.rendered == 0 ? 0.0 : 1000.0 * frames.render_seconds / frames.rendered, stopwatch.Seconds());
    PrintProxyDetail(project, detail);
  }
  return 0;
}

}  // namespace

void RegisterFlyaround(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<FlyaroundCommandOptions>();
  CLI::App* command = app.add_subcommand(
      "flyaround", "Render a fly-around video along a camera path (resumable, shardable)");
  AddProjectFlags(command, &options->project);
  command->add_option("-o,--output", options->output,
                      "Output video (.mp4, H.264 yuv420p); default <project name>_flyaround.mp4");
  command->add_option("--path", options->path,
                      "auto (orbit when the cameras surround the subject, else an arc over the "
                      "azimuths they span, there and back), orbit (circle around the scene at the "
                      "photos' radius and height), photos (spline through the source cameras in "
                      "name order), or keyframes FILE.json")
      ->capture_default_str();
  command->add_option("--frames", options->frames, "Number of frames")->capture_default_str();
  command->add_option("--preselect-window", options->preselect_window,
                      "Frames each side whose preselected photos a frame blends: a photo enters or "
                      "leaves the video over 2N+1 frames instead of popping (0: each frame its own)")
      ->capture_default_str();
  command->add_option("--fps", options->fps, "Frames per second of the video")->capture_default_str();
  command->add_option("--size", options->size, "Frame size WxH")->capture_default_str();
  command->add_option("--frames-dir", options->frames_dir,
                      "Folder for the frames (default OUT_frames beside the video)");
  command->add_option("--frames-range", options->frames_range,
                      "Render only frames A..B-1 of the path (A:B, either side may be empty)");
  command->add_option("--shard", options->shard,
                      "Render only every N-th frame starting at I (I/N), for parallel renders");
  command->add_flag("--gif", options->gif, "Also write a GIF preview beside the video");
  command->add_flag("--no-encode", options->no_encode, "Render frames only; do not encode");
  command->add_flag("--overwrite", options->overwrite,
                    "Re-render frames that already exist, even from other settings");
  command->add_flag("-q,--quiet", options->quiet, "No progress or summary output");
  command->add_option("--progress-every", options->progress_every,
                      "When stderr is not a terminal, print progress every N frames (default 10%)");
  options->render.background = "environment";
  AddRenderFlags(command, &options->render);
  AddSourceFlags(command, &options->sources);
  AddMeshFlags(command, &options->mesh);
  command->callback([runner, options] { *runner = [options] { return RunFlyaround(*options); }; });
}

}  // namespace vdtm::cli
