// `vdtm export-web`: a self-contained static site that renders a project by view-dependent
// texture mapping in the browser (WebGL2), with the same blend as `vdtm render`
// (render/compositor.cc: thesis fitness, k-best ULR weights with views counted by their
// feathers' slot shares, depth-map visibility, feathering).
//
// The site (OUT_DIR):
//   index.html, viewer.js, *.glsl   the viewer (web/site, embedded in the binary: web_assets.h)
//   scene.json                      the local frame's origin (world), the proxy's bounds, the
//                                   blend's defaults, and per photo its files, exported size,
//                                   pinhole intrinsics and cam_from_local pose (COLMAP
//                                   convention: x right, y down, z forward; upper-left pixel
//                                   centre at (0.5, 0.5)) in the frame re-centred on the proxy
//   proxy.bin                       "VDTMPRX1", uint32 vertex and face counts, float32 xyz per
//                                   vertex (local frame), uint32 vertex indices per face; LE
//   photos/NNN.jpg, NNN_w.png       each photo as the renderer prepares it (undistorted to its
//                                   ideal pinhole, render/source_view.h): sRGB colour as JPEG,
//                                   and its feather weight (frame border, masks, reserved blue,
//                                   proxy silhouettes) as an 8-bit grey PNG
// Depth maps are rendered in the browser from proxy.bin, one per photo.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "importers/project.h"
#include "render/render_options.h"

namespace vdtm {

struct WebExportOptions {
  // Longest side of the exported photos in pixels; 0 = the largest (at most the photos' own)
  // that keeps the whole site within `budget_bytes`.
  int photo_size = 0;
  size_t budget_bytes = 60ull << 20;
  int jpeg_quality = 90;
  // The blend's parameters the viewer starts with (k, epsilon, depth bias, feathering).
  RenderOptions render;

  bool Validate(std::string* why) const;
};

struct WebExportReport {
  int photos = 0;
  int photo_width = 0, photo_height = 0;  // of the largest exported photo
  size_t bytes = 0;                        // the whole site
  double seconds = 0.0;
};

// Writes the site into `out_dir` (created; files there replaced atomically). The caller checks
// `out_dir` against the project's inputs (OutputPolicy). Throws InputError for an unreadable
// photo, or when even `photo_size` 64 exceeds the budget.
WebExportReport ExportWebSite(const Project& project, const std::filesystem::path& out_dir,
                              const WebExportOptions& options);

}  // namespace vdtm
