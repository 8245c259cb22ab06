// Refining a loaded project (`vdtm refine`): its photos checked against the memory budget and
// loaded through the project's one loader, the refinement run, and its report as text or JSON.
#pragma once

#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "importers/project.h"
#include "refine/refine.h"

namespace vdtm {

// Whether the refinement of `project` has a photometric term, so loads its photos: a weight
// above 0 and a mesh.
bool RefineUsesPhotos(const Project& project, const RefineOptions& options);

// Refines `project`'s model (RefineReconstruction) into *refined and, with
// options.align_mesh, the aligned proxy into *aligned. When the photometric term is on
// (RefineUsesPhotos), first checks that the photos and what the refinement builds from
// them fit in `memory_budget` bytes and in the machine (InputError naming --memory-budget), then
// loads them (LoadProjectPhotos: 8-bit sRGB with validity from masks and pure blue).
RefineReport RefineProject(const Project& project, const RefineOptions& options,
                           size_t memory_budget, Reconstruction* refined, TriangleMesh* aligned);

// The report as `vdtm refine --json` writes it; `output` is the refined model's folder.
nlohmann::json RefineReportJson(const RefineReport& report, const std::filesystem::path& output);

// The report as `vdtm refine` prints it.
void WriteRefineReportText(const RefineReport& report, const std::filesystem::path& output,
                           std::FILE* out);

}  // namespace vdtm
