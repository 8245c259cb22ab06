#include "video/flyaround.h"

#include <algorithm>

#include "core/error.h"
#include "core/stopwatch.h"
#include "importers/image_io.h"
#include "render/renderer.h"
#include "video/frame_manifest.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// The selected frames not complete in the folder yet (all of them with `overwrite`); marks the
// complete ones in *done.
std::vector<int> FramesToRender(const FlyaroundOptions& options, const std::vector<int>& selected,
                                std::vector<bool>* done) {
  std::vector<int> todo;
  for (int frame : selected) {
    if (!options.overwrite &&
        FrameIsComplete(FramePath(options.frames_dir, frame, options.frames), options.width, options.height)) {
      (*done)[frame] = true;
    } else {
      todo.push_back(frame);
    }
  }
  return todo;
}

// Renders `todo` into the frames folder, each over the video's background.
void RenderFrames(const Project& project, const CameraPath& path, const FlyaroundOptions& options,
                  const std::vector<int>& todo, Progress* progress,
                  const std::function<void(const PathSupport&, size_t)>& on_support, std::vector<bool>* done,
                  FlyaroundFrames* result) {
  const Stopwatch prepare_stopwatch;
  Renderer renderer(*project.mesh, options.render, options.store);
  result->prepared = AddProjectSources(project, {}, &renderer);
  if (result->prepared.names.empty()) {
    throw InputError(project.paths.sparse_dir.string(), "no photographs to render from");
  }
  result->prepare_seconds = prepare_stopwatch.Seconds();
  // Before spending minutes on frames no photo can show, say which they are.
  if (on_support) {
    on_support(MeasurePathSupport(renderer, project.model, path, options.frames, todo, options.width, options.height),
               todo.size());
  }
  Background background = options.background;
  if (background.kind == Background::Kind::kTransparent) background.kind = Background::Kind::kBlack;
  const Stopwatch render_stopwatch;
  PathPhotoSets photo_sets(renderer, path, options.frames, options.width, options.height,
                           options.preselect_window);
  RenderResult render;
  for (int frame : todo) {
    const PathPose pose = path.Frame(frame, options.frames);
    renderer.Render(FrameIntrinsics(pose, options.width, options.height), pose.cam_from_world, {}, &render,
                    photo_sets.Presence(frame));
    if (render.dropped_for_budget > 0) {
      ++result->over_budget;
      result->most_dropped = std::max(result->most_dropped, render.dropped_for_budget);
    }
    if (std::count(render.state.begin(), render.state.end(), PixelState::kHole) > 0) {
      result->with_holes.push_back(frame);
    }
    WriteImageLinear(FramePath(options.frames_dir, frame, options.frames),
                     OverBackground(render.color, background, render.environment));
    (*done)[frame] = true;
    if (progress != nullptr) progress->Step();
  }
  result->render_seconds = render_stopwatch.Seconds();
  result->store_stats = renderer.store().stats();
  result->store_options = renderer.store().options();
}

}  // namespace

nlohmann::json FlyaroundManifest(const FlyaroundOptions& options, const Project& project) {
  nlohmann::json manifest = options.settings;
  manifest["inputs"] = InputsFingerprint(project);
  manifest["path"] = options.path_identity;
  manifest["frames"] = options.frames;
  manifest["width"] = options.width;
  manifest["height"] = options.height;
  return manifest;
}

FlyaroundFrames RenderFlyaroundFrames(const Project& project, const CameraPath& path,
                                      const FlyaroundOptions& options, Progress* progress,
                                      const std::function<void(const PathSupport&, size_t)>& on_support) {
  VDTM_CHECK(project.mesh.has_value());
  if (ClaimFramesFolder(options.frames_dir, FlyaroundManifest(options, project), options.overwrite)) {
    RemoveFrames(options.frames_dir, options.frames);
  }
  FlyaroundFrames result;
  const std::vector<int> selected = options.selection.Frames(options.frames);
  std::vector<bool> done(options.frames, false);  // verified or rendered by this run
  const std::vector<int> todo = FramesToRender(options, selected, &done);
  result.selected = selected.size();
  result.rendered = todo.size();
  if (progress != nullptr) progress->Skip(static_cast<int>(selected.size() - todo.size()));
  if (!todo.empty()) RenderFrames(project, path, options, todo, progress, on_support, &done, &result);
  for (int frame = 0; frame < options.frames; ++frame) {
    if (!done[frame] &&
        !FrameIsComplete(FramePath(options.frames_dir, frame, options.frames), options.width, options.height)) {
      ++result.missing;
    }
  }
  return result;
}

void EncodeFlyaround(const FlyaroundOptions& options, const fs::path& video, bool gif, const EncodeOptions& encode) {
  const std::string pattern = FramePattern(options.frames_dir, options.frames);
  EncodeMp4(pattern, video, encode);
  if (gif) EncodeGif(pattern, fs::path(video).replace_extension(".gif"), encode);
}

}  // namespace vdtm
