// The manifest of a frames folder, flyaround.json: the settings that decide the frames' pixels
// and a fingerprint of the inputs they were rendered from, so that a resumed or sharded render
// reuses only frames of the same render, from the same project.
#pragma once

#include <filesystem>

#include <nlohmann/json.hpp>

#include "importers/project.h"

namespace vdtm {

// What the frames were rendered from: the model files' and the mesh's content, and the photos'
// and masks' names, sizes and modification times (photographs may be gigabytes; a copy that
// changes their times makes frames render again, which is safe). Throws InputError naming an
// unreadable model or mesh file.
nlohmann::json InputsFingerprint(const Project& project);

// Makes `frames_dir` (created if needed) the folder of the render `manifest` describes:
//  - its flyaround.json must equal `manifest`, else InputError naming the entry that differs;
//  - without a flyaround.json, PNG files in it cannot be verified: InputError naming the folder;
//  - `overwrite` skips both checks and writes `manifest`.
// Returns true when the folder held frames of another (or an unknown) render that `overwrite`
// replaced: none of its frames may be reused, also those outside this run's selection.
bool ClaimFramesFolder(const std::filesystem::path& frames_dir, const nlohmann::json& manifest,
                       bool overwrite);

}  // namespace vdtm
