// importers/ is the I/O layer (docs/layers.md): every user-facing file format is parsed and
// written here (COLMAP models, PLY/OBJ meshes, images and masks, the project folder), in both
// directions, not only imported; the layers above work on the in-memory types.
//
// A vdtm PROJECT is a COLMAP workspace folder:
//   images/            the photographs, named as in the model
//   sparse/0/ | sparse/  the COLMAP model (.bin or .txt)
//   masks/             optional, COLMAP's convention masks/<image name>.png, black = ignore
//   proxy.ply | proxy.obj  the proxy mesh (optional for `info`, needed for rendering)
// Each part can be overridden.
//
// COLMAP's dense workspace (what `colmap image_undistorter` + patch_match_stereo + stereo_fusion
// + poisson_mesher / delaunay_mesher write) is a project as it stands: images/ (undistorted),
// sparse/ (the PINHOLE model, directly), stereo/ (ignored), fused.ply (the fused points, which
// `info` reports) and meshed-poisson.ply / meshed-delaunay.ply. Without proxy.ply or proxy.obj
// the Poisson mesh is the proxy, else the Delaunay one: Poisson's surface is closed and smooth,
// so it covers what the photos saw without holes (a hole in the proxy is a hole in every render,
// where the photos could only be blended onto a surface that exists), and the faces it invents
// where no photo looked (the closed back, far skirts) are dropped before rendering
// (simplify/proxy_detail.h). The Delaunay mesh keeps COLMAP's free-space constraints, but is
// rough (spikes where the fused points are noisy) and open where points are missing.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/output_policy.h"
#include "geometry/mesh.h"
#include "importers/colmap/colmap_io.h"
#include "importers/mesh/mesh_io.h"
#include "scene/reconstruction.h"

namespace vdtm {

struct ProjectOptions {
  std::filesystem::path project_dir;
  std::filesystem::path images_dir;  // empty: project_dir/images
  std::filesystem::path sparse_dir;  // empty: project_dir/sparse/0, else project_dir/sparse
  std::filesystem::path masks_dir;   // empty: project_dir/masks if it exists
  // empty: project_dir/proxy.ply, else proxy.obj, else meshed-poisson.ply, else
  // meshed-delaunay.ply, if present
  std::filesystem::path mesh_path;
};

// The mesh files a project folder is searched for, in the order the first found wins.
inline constexpr const char* kProjectMeshNames[] = {"proxy.ply", "proxy.obj", "meshed-poisson.ply",
                                                    "meshed-delaunay.ply"};

struct ProjectPaths {
  std::filesystem::path images_dir;
  std::filesystem::path sparse_dir;
  std::filesystem::path masks_dir;  // empty when the project has no masks
  std::filesystem::path mesh_path;  // empty when the project has no mesh
  // Meshes of kProjectMeshNames found in the folder but not chosen (mesh_path won, or --mesh).
  std::vector<std::filesystem::path> other_meshes;
  std::filesystem::path fused_path;  // the dense workspace's fused.ply; empty when absent
};

// Throws InputError when a required part (images folder, model folder) is missing, or an
// override names something that does not exist.
ProjectPaths ResolveProjectPaths(const ProjectOptions& options);

// The project's inputs (photos, masks and model folders, mesh file) in a policy that refuses
// outputs onto or inside them; commands add their further inputs (--views, --path FILE).
OutputPolicy ProjectInputs(const ProjectPaths& paths);

// Throws InputError when `name` is absolute or escapes `folder` through "..".
std::filesystem::path ResolveInside(const std::filesystem::path& folder, const std::string& name,
                                    const std::string& what_for_errors);

struct Project {
  ProjectPaths paths;
  Reconstruction model;
  ColmapFormat format = ColmapFormat::kText;
  std::optional<TriangleMesh> mesh;  // nullopt when no mesh was found
  MeshReadReport mesh_report;
  std::vector<std::string> warnings;  // tolerated inconsistencies of the model

  std::filesystem::path ImagePath(const Image& image) const;
  // Empty when the project has no masks folder or no mask for this image.
  std::filesystem::path MaskPath(const Image& image) const;
};

// Loads the model and mesh (not the photographs). Image names are checked to stay inside the
// images folder.
Project LoadProject(const ProjectOptions& options);

// The state of one registered image's file (and mask) on disk.
struct ImageFileStatus {
  enum class State { kOk, kMissing, kUnreadable, kWrongSize, kBadMask };
  const Image* image = nullptr;
  State state = State::kOk;
  int width = 0;   // as found in the file (0 when missing/unreadable)
  int height = 0;
  bool wide = false;    // more than 8 bits per channel (ImageHeader::wide)
  std::string message;  // the InputError text for anything but kOk
};

// Decodes every registered image in full, as rendering will (a truncated or corrupt file is
// kUnreadable, with the decoder's complaint), checks its size against the camera, and loads its
// mask as rendering will (undecodable or another size: kBadMask). Order follows the model.
std::vector<ImageFileStatus> CheckImageFiles(const Project& project);

// Everything that stops the project from rendering, one message each (file problems from
// CheckImageFiles, a model without registered images); empty when the project is usable.
std::vector<std::string> ProjectProblems(const Project& project,
                                         const std::vector<ImageFileStatus>& files);

// Per-pixel validity of one photograph: 1 = usable, 0 = masked (mask file black, or the
// photograph's pixel reserved blue, thesis §6.5.2: exactly (0, 0, 255) in a lossless file,
// within a tolerance and dilated over the chroma fringe in a JPEG; reserved_blue.h).
FloatImage LoadValidity(const Project& project, const Image& image, const FloatImage& photo_linear);
// The same for a photo decoded as 8-bit sRGB (ReadImageSrgb8): 1 byte per pixel, 1 = usable;
// empty when every pixel is usable (no mask, no pure blue).
std::vector<uint8_t> LoadValidity8(const Project& project, const Image& image, const Image8& photo);

}  // namespace vdtm
