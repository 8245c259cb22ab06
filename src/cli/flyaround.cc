// `vdtm flyaround PROJECT [-o OUT.mp4]`: render a camera path frame by frame, resumably, and
// encode the frames into an H.264 video.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/mesh_flags.h"
#include "cli/project_flags.h"
#include "cli/render_flags.h"
#include "cli/source_flags.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/stopwatch.h"
#include "importers/image_io.h"
#include "path/auto_path.h"
#include "path/camera_path.h"
#include "path/path_support.h"
#include "render/project_render.h"
#include "video/encoder.h"
#include "video/frame_manifest.h"
#include "video/frame_plan.h"

namespace vdtm::cli {
namespace {

namespace fs = std::filesystem;

struct FlyaroundOptions {
  ProjectOptions project;
  fs::path output;
  fs::path frames_dir;
  std::string path = "auto";
  int frames = 360;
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

std::unique_ptr<CameraPath> MakePath(const FlyaroundOptions& options, const Project& project,
                                     std::string* identity) {
  BoundingBox scene = ComputeBoundingBox(*project.mesh);
  if (options.path == "auto") {
    AutoPath chosen = MakeAutoPath(project.model, scene);
    if (!options.quiet) std::fprintf(stderr, "flyaround: path auto: %s\n", chosen.description.c_str());
    *identity = "auto";
    return std::move(chosen.path);
  }
  if (options.path == "orbit") {
    *identity = "orbit";
    return MakeOrbitPath(project.model, scene);
  }
  if (options.path == "photos") {
    *identity = "photos";
    return MakePhotosPath(project.model);
  }
  const fs::path file(options.path);
  if (file.extension() != ".json") {
    throw InputError("--path", "expected auto, orbit, photos or a keyframe FILE.json, got '" + options.path + "'");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), "cannot open camera path file");
  std::stringstream text;
  text << in.rdbuf();
  *identity = "file:" + text.str();
  std::istringstream again(text.str());
  return ReadKeyframesJson(again, file.string(), EstimateUp(project.model),
                           MedianVerticalFov(project.model));
}

// The settings that decide the frames' pixels, so a resumed or sharded render never mixes
// frames of different renders.
nlohmann::json Manifest(const FlyaroundOptions& options, const Project& project,
                        const std::string& path_identity, int width, int height) {
  const RenderOptions& r = options.render.render;
  return {{"inputs", InputsFingerprint(project)},
          {"path", path_identity},
          {"frames", options.frames},
          {"width", width},
          {"height", height},
          {"k", r.k},
          {"fitness", options.render.fitness},
          {"blend", options.render.blend},
          {"feather", r.source.feather_fraction},
          {"depth_scale", r.source.depth_map_scale},
          {"depth_bias", r.depth_bias_pixels},
          {"fill", !options.render.no_fill},
          {"fill_limit", r.fill_limit},
          {"background", options.render.background},
          {"mipmaps", !options.render.no_mipmaps},
          {"weights", options.render.weights},
          {"subdivide", r.subdivide},
          {"preselect", options.render.Resolve().PreselectCap()},
          {"supersample", r.supersample},
          {"exposure", options.render.exposure},
          {"mesh_faces", options.mesh.faces},
          {"mesh_error", options.mesh.error_pixels}};
}

int RunFlyaround(FlyaroundOptions& options) {
  const Stopwatch stopwatch;
  const RenderOptions render_options = options.render.Resolve();
  int width = 0, height = 0;
  ParseSize(options.size, "--size", &width, &height);
  CheckFrameFitsInMemory(width, height, render_options.supersample, "--size");
  if (options.frames < 1 || options.frames > 1000000) {
    throw InputError("--frames", "expected 1..1000000 frames, got " + std::to_string(options.frames));
  }
  EncodeOptions encode;
  encode.fps = options.fps;
  std::string why;
  if (!encode.Validate(&why)) throw InputError("--fps", why);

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
  if (!selection.Validate(options.frames, &why)) throw InputError("--frames-range", why);

  Project project = LoadProjectWithMesh(options.project, "; fit one with `vdtm proxy`");
  if (options.output.empty()) {
    fs::path name = fs::absolute(options.project.project_dir).lexically_normal().filename();
    if (name.empty()) name = "vdtm";
    options.output = name.string() + "_flyaround.mp4";
  }
  if (options.frames_dir.empty()) {
    options.frames_dir = options.output.parent_path() / (options.output.stem().string() + "_frames");
  }
  OutputPolicy outputs = ProjectInputs(project.paths);
  if (options.path != "auto" && options.path != "orbit" && options.path != "photos") outputs.AddInput(options.path, "camera path file");
  if (!options.no_encode) outputs.CheckFile(options.output, "-o");
  if (!options.no_encode && options.gif) {
    outputs.CheckFile(fs::path(options.output).replace_extension(".gif"), "--gif");
  }
  outputs.CheckFolder(options.frames_dir, "--frames-dir");
  // Before the path: an orbit frames the mesh the photos saw, not the skirts of a Poisson mesh.
  const ProxyDetailReport detail = ReduceProjectMesh(&project, options.mesh, &options.sources);
  std::string path_identity;
  const std::unique_ptr<CameraPath> path = MakePath(options, project, &path_identity);

  if (ClaimFramesFolder(options.frames_dir, Manifest(options, project, path_identity, width, height),
                        options.overwrite)) {
    RemoveFrames(options.frames_dir, options.frames);
  }

  const std::vector<int> frames = selection.Frames(options.frames);
  std::vector<int> todo;
  std::vector<bool> done(options.frames, false);  // verified or rendered by this run
  for (int frame : frames) {
    if (!options.overwrite && FrameIsComplete(FramePath(options.frames_dir, frame, options.frames), width, height)) {
      done[frame] = true;
    } else {
      todo.push_back(frame);
    }
  }

  double prepare_seconds = 0.0, render_seconds = 0.0;
  size_t source_count = 0;
  Progress progress("flyaround", static_cast<int>(frames.size()), options.quiet, options.progress_every);
  progress.Skip(static_cast<int>(frames.size() - todo.size()));
  if (!todo.empty()) {
    const Stopwatch prepare_stopwatch;
    Renderer renderer(*project.mesh, render_options,
                      options.sources.Resolve(project, width, height, render_options.supersample));
    const PrepareReport prepared = AddProjectSources(project, {}, &renderer);
    source_count = prepared.names.size();
    if (source_count == 0) throw InputError(project.paths.sparse_dir.string(), "no photographs to render from");
    prepare_seconds = prepare_stopwatch.Seconds();

    // Before spending minutes on frames no photo can show, say which they are.
    const PathSupport support =
        MeasurePathSupport(renderer, project.model, *path, options.frames, todo, width, height);
    if (!support.unsupported.empty()) {
      std::fprintf(stderr, "vdtm: warning: %zu of %zu frames leave the photos' support (a photo within "
                           "%.0f deg sees less than half of the proxy they show, or they show little "
                           "of it): frames %s; --path auto stays where the photos are\n",
                   support.unsupported.size(), todo.size(), SupportOptions{}.max_angle_deg,
                   FrameRanges(support.unsupported).c_str());
    }

    Background video_background = options.render.ResolveBackground();
    if (video_background.kind == Background::Kind::kTransparent) video_background.kind = Background::Kind::kBlack;
    const Stopwatch render_stopwatch;
    int frames_over_budget = 0, most_dropped = 0;
    std::vector<int> frames_with_holes;
    for (int frame : todo) {
      const PathPose pose = path->Frame(frame, options.frames);
      const RenderResult result = renderer.Render(FrameIntrinsics(pose, width, height), pose.cam_from_world);
      if (result.dropped_for_budget > 0) {
        ++frames_over_budget;
        most_dropped = std::max(most_dropped, result.dropped_for_budget);
      }
      if (std::count(result.state.begin(), result.state.end(), PixelState::kHole) > 0) {
        frames_with_holes.push_back(frame);
      }
      // Video frames are opaque: the render over its background (transparent is black here).
      WriteImageLinear(FramePath(options.frames_dir, frame, options.frames),
                       OverBackground(result.color, video_background, result.environment));
      done[frame] = true;
      progress.Step();
    }
    render_seconds = render_stopwatch.Seconds();
    if (!options.quiet) std::fprintf(stderr, "flyaround: %s\n", DescribeSources(prepared, renderer.store()).c_str());
    if (!frames_with_holes.empty() && !options.quiet) {
      std::fprintf(stderr, "flyaround: %zu frames keep holes no photo saw that are too large to "
                           "fill (--fill-limit %.3g of the diagonal), which show the --background: frames %s\n",
                   frames_with_holes.size(), render_options.fill_limit,
                   FrameRanges(frames_with_holes).c_str());
    }
    if (frames_over_budget > 0) {
      std::fprintf(stderr, "vdtm: warning: %d of %zu frames blended from fewer photos than preselection "
                           "kept (up to %d left out) to fit --memory-budget %s; raise it for the full "
                           "blend\n",
                   frames_over_budget, todo.size(), most_dropped,
                   FormatBytes(renderer.store().options().budget_bytes).c_str());
    }
  }
  progress.Finish();

  int missing = 0;
  for (int frame = 0; frame < options.frames; ++frame) {
    if (!done[frame] && !FrameIsComplete(FramePath(options.frames_dir, frame, options.frames), width, height)) {
      ++missing;
    }
  }
  const bool all_done = missing == 0;
  if (!options.no_encode && all_done) {
    const Stopwatch encode_stopwatch;
    const std::string pattern = FramePattern(options.frames_dir, options.frames);
    EncodeMp4(pattern, options.output, encode);
    if (options.gif) {
      fs::path gif = options.output;
      gif.replace_extension(".gif");
      EncodeGif(pattern, gif, encode);
    }
    if (!options.quiet) {
      std::fprintf(stderr, "flyaround: encoded %s (%d frames at %.6g fps) in %.1f s\n",
                   options.output.string().c_str(), options.frames, options.fps, encode_stopwatch.Seconds());
    }
  } else if (!options.no_encode && !options.quiet) {
    std::fprintf(stderr, "flyaround: %d frames outside this run's %s are still missing in %s; the "
                         "video is encoded by the run that completes them (or run again without "
                         "--shard/--frames-range)\n",
                 missing, options.shard.empty() ? "--frames-range" : "--shard",
                 options.frames_dir.string().c_str());
  }
  if (!options.quiet) {
    std::printf("%zu frames rendered (%zu already there) at %dx%d from %zu photos: prepare %.2f s, "
                "%.1f ms/frame, total %.1f s\n",
                todo.size(), frames.size() - todo.size(), width, height, source_count, prepare_seconds,
                todo.empty() ? 0.0 : 1000.0 * render_seconds / todo.size(), stopwatch.Seconds());
    PrintProxyDetail(project, detail);
  }
  return 0;
}

}  // namespace

void RegisterFlyaround(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<FlyaroundOptions>();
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
