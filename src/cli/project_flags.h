// The flags every subcommand that reads a PROJECT shares: the folder and overrides of its parts.
#pragma once

#include <CLI/CLI.hpp>

#include "importers/project.h"

namespace vdtm::cli {

// Adds PROJECT (positional, required) and --images/--sparse/--masks/--mesh to `command`.
inline void AddProjectFlags(CLI::App* command, ProjectOptions* options) {
  command->add_option("PROJECT", options->project_dir,
                      "COLMAP workspace: images/, sparse/0/ (or sparse/), optional masks/ and "
                      "proxy.ply or proxy.obj; or COLMAP's dense workspace (images/, sparse/, "
                      "meshed-poisson.ply or meshed-delaunay.ply)")
      ->required();
  command->add_option("--images", options->images_dir, "Photographs folder (default PROJECT/images)");
  command->add_option("--sparse", options->sparse_dir,
                      "COLMAP model folder, .bin or .txt (default PROJECT/sparse/0 or PROJECT/sparse)");
  command->add_option("--masks", options->masks_dir,
                      "Masks folder, masks/<image name>.png, black = ignore (default PROJECT/masks)");
  command->add_option("--mesh", options->mesh_path, "Proxy mesh, PLY or OBJ (default PROJECT/proxy.ply|obj, else "
                      "meshed-poisson.ply, else meshed-delaunay.ply)");
}

}  // namespace vdtm::cli
