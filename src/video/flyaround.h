// A fly-around (`vdtm flyaround`): the frames of a camera path rendered into a frames folder,
// resumably and shardably, then encoded into a video. The folder's manifest (frame_manifest.h)
// keeps a resumed or sharded render from mixing frames of different renders; frames already
// complete are kept. Video frames are opaque: each render is composited over its background,
// a transparent background taken as black.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "importers/project.h"
#include "path/camera_path.h"
#include "video/path_photo_sets.h"
#include "video/path_support.h"
#include "render/environment.h"
#include "render_io/project_render.h"
#include "render/render_options.h"
#include "render/source_store.h"
#include "video/encoder.h"
#include "video/frame_plan.h"

namespace vdtm {

struct FlyaroundOptions {
  int frames = 360;  // frames of the whole path
  int width = 1280, height = 720;
  FrameSelection selection;  // the frames this run renders
  std::filesystem::path frames_dir;
  bool overwrite = false;  // re-render frames that exist, even of other settings
  RenderOptions render;
  // Frames each side whose preselected photo sets a frame blends (path_photo_sets.h).
  int preselect_window = kDefaultPhotoSetWindow;
  Background background;
  SourceStoreOptions store;
  // What identifies the path (frame_manifest.h): "auto", "orbit", "photos" or "file:" + its text.
  std::string path_identity;
  // The render settings recorded in the manifest besides the inputs, the path, the frame count
  // and the size (`vdtm flyaround` records its render flags).
  nlohmann::json settings = nlohmann::json::object();
};

struct FlyaroundFrames {
  size_t selected = 0;  // frames of this run's selection
  size_t rendered = 0;  // rendered by this run (the others were complete already)
  // How the sources were obtained and held, when frames were rendered (else all empty).
  PrepareReport prepared;
  SourceStore::Stats store_stats;
  SourceStoreOptions store_options;
  double prepare_seconds = 0.0, render_seconds = 0.0;
  std::vector<int> with_holes;  // frames that keep holes too large to fill
  int over_budget = 0;          // frames blended from fewer photos than preselection kept ...
  int most_dropped = 0;         // ... and the most photos left out of one
  int missing = 0;              // frames of the whole path still missing in the folder
};

// The manifest `options` and `project` give the frames folder.
nlohmann::json FlyaroundManifest(const FlyaroundOptions& options, const Project& project);

// Claims options.frames_dir for this render (InputError when it holds frames of another) and
// renders the selected frames that are not complete yet along `path`, stepping `progress` (may be
// null; the caller finishes it). Before the first frame,
// `on_support` (when set) hears which of them leave the photos' support. Throws InputError when
// the project has no photographs to render from.
FlyaroundFrames RenderFlyaroundFrames(
    const Project& project, const CameraPath& path, const FlyaroundOptions& options, Progress* progress,
    const std::function<void(const PathSupport&, size_t frames_to_render)>& on_support = {});

// Encodes the complete frames folder into `video` (H.264) and, with `gif`, a GIF preview beside it.
void EncodeFlyaround(const FlyaroundOptions& options, const std::filesystem::path& video, bool gif,
                     const EncodeOptions& encode);

}  // namespace vdtm
