// What `vdtm info` reports of a project: every file it loads checked, the model's statistics,
// the mesh as rendering will model it (simplify/proxy_detail.h), the default fly-around
// (path/auto_path.h), the memory budget and the source cache; printed as text or JSON.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "importers/project.h"
#include "path/auto_path.h"
#include "render/source_budget.h"
#include "simplify/proxy_detail.h"

namespace vdtm {

// What the report needs besides the project: the flags' resolved values.
struct ProjectInfoOptions {
  std::filesystem::path project_dir;  // as given on the command line, printed as it is
  int coverage_resolution = 256;      // larger side, pixels, of the proxy-coverage rasterisation
  ProxyDetailOptions mesh_detail;     // --mesh-faces, --mesh-error
  std::filesystem::path prepared_cache_dir;  // where the reduced mesh is cached (with a mesh)
  size_t memory_budget = 0;                  // bytes
  bool memory_budget_given = false;          // --memory-budget (else the default)
  std::filesystem::path cache_dir;           // the source cache measured
  size_t cache_limit = 0;                    // bytes, 0: none
};

struct ProjectInfo {
  std::filesystem::path project_dir;
  std::vector<ImageFileStatus> files;  // per image, model order
  std::vector<double> coverage;        // per image, the proxy's share of the frame; -1: no mesh
  BoundingBox camera_box, point_box, mesh_box, scene_box;  // world frame
  size_t track_total = 0;     // observations summed over the points
  double error_total = 0.0;   // reprojection errors summed over the points, pixels
  size_t masks_found = 0;
  std::vector<std::string> problems;  // ProjectProblems: empty when the project is usable
  ProxyDetailReport detail;           // what rendering models of the mesh
  uint64_t fused_points = 0;          // in COLMAP's fused.ply, when there is one
  size_t memory_budget = 0;
  bool memory_budget_given = false;
  uint64_t physical_memory = 0;
  size_t largest_source = 0;  // bytes of the largest whole prepared source
  bool wide_sources = false;  // some camera's photos have more than 8 bits (kept as half floats)
  std::filesystem::path cache_dir;
  CacheUsage cache;
  size_t cache_limit = 0;
  std::optional<AutoPath> auto_path;  // the default fly-around (none without images)
};

// Computes the report of `project` (reducing a copy of its mesh, cached in
// options.prepared_cache_dir).
ProjectInfo ComputeProjectInfo(const Project& project, const ProjectInfoOptions& options);

// The report as `vdtm info` prints it, one line per item and a line per photo.
void WriteProjectInfoText(const Project& project, const ProjectInfo& info, std::FILE* out);

// The report as `vdtm info --json` prints it.
nlohmann::json ProjectInfoJson(const Project& project, const ProjectInfo& info);

}  // namespace vdtm
