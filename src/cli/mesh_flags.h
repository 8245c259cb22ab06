// --mesh-faces and --mesh-error, shared by the subcommands that render (render, flyaround, eval,
// bench, prepare) and by info: how much of a big proxy is modelled (simplify/proxy_detail.h).
#pragma once

#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "cli/source_flags.h"
#include "core/error.h"
#include "importers/project.h"
#include "simplify/proxy_detail.h"

namespace vdtm::cli {

struct MeshFlags {
  std::string faces = "auto";
  double error_pixels = ProxyDetailOptions{}.error_pixels;

  // Throws InputError naming the flag.
  ProxyDetailOptions Resolve() const {
    ProxyDetailOptions options;
    ParseMeshFaces(faces, &options);
    options.error_pixels = error_pixels;
    std::string why;
    if (!options.Validate(&why)) throw InputError("--mesh-error", why);
    return options;
  }
};

inline void AddMeshFlags(CLI::App* command, MeshFlags* flags) {
  command->add_option("--mesh-faces", flags->faces,
                      "How much of the proxy to model: auto (a mesh of more than 65535 faces loses "
                      "the faces no photo sees and is simplified within --mesh-error), all (every "
                      "face as loaded), or N (unseen faces dropped, then simplified to at most N "
                      "faces)")
      ->default_str("auto");
  command->add_option("--mesh-error", flags->error_pixels,
                      "Error bound of --mesh-faces auto, in pixels of the photos where they see "
                      "the surface closest")
      ->default_str("0.25")
      ->check(CLI::PositiveNumber);
}

// Reduces the project's mesh as the flags say, cached in the source cache (SourceFlags), and
// returns what was done. A project without a mesh is left as it is.
inline ProxyDetailReport ReduceProjectMesh(Project* project, const MeshFlags& flags,
                                           SourceFlags* sources) {
  const ProxyDetailOptions options = flags.Resolve();
  if (!project->mesh) return {};
  return ReduceProxy(options, project->model, sources->PreparedCacheDir(*project), &*project->mesh);
}

// "proxy     meshed-poisson.ply: 1048576 faces -> ... ", for a command's summary.
inline void PrintProxyDetail(const Project& project, const ProxyDetailReport& report) {
  if (!report.reduced) return;
  std::printf("proxy     %s: %s\n", project.paths.mesh_path.string().c_str(), report.Describe().c_str());
}

}  // namespace vdtm::cli
