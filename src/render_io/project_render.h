// A project's photographs as render sources: loaded (through the I/O layer), keyed and added to
// a renderer. Rendering takes images; this layer, above render and the I/O layer, reads them.
#pragma once

#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "importers/project.h"
#include "render/renderer.h"
#include "render/source_budget.h"

namespace vdtm {

// One registered photograph of a project, decoded as 8-bit sRGB (ReadImageSrgb8), or, where
// its precision asks for more (StoresWide), as linear half floats (ReadImageHalfLinear, `wide`;
// `photo` then empty), with its validity from the mask and pure blue (LoadValidity8), and the
// key of its content (the photo's and the mask's bytes and the storage chosen;
// Renderer::AddToKey completes it).
struct ProjectPhoto {
  const Image* image = nullptr;
  Image8 photo;
  HalfImage wide;
  std::vector<uint8_t> validity;
  SourceKey content;
};
using SourcePrecision = SourceViewOptions::Precision;
// Whether the photo of `image` is stored as half floats at `precision`: k16 always, k8 never,
// kAuto where the file has more than 8 bits per channel (16-bit, float: its header says).
bool StoresWide(const Project& project, const Image& image, SourcePrecision precision);
// Throws InputError for a missing or unreadable photo or mask, or one whose size differs from
// its camera's.
ProjectPhoto LoadProjectPhoto(const Project& project, const Image& image,
                              SourcePrecision precision = SourcePrecision::k8);
// The content key alone (hashing the files, decoding nothing); `wide`: StoresWide.
SourceKey ProjectPhotoContentKey(const Project& project, const Image& image, bool wide = false);

// Every registered photograph of `project` except those named in `exclude`, in model order,
// loaded in parallel; for preparing renderers of several option sets from (about 4 bytes per
// pixel resident, 7 for a wide photo).
std::vector<ProjectPhoto> LoadProjectPhotos(const Project& project,
                                            const std::vector<std::string>& exclude,
                                            SourcePrecision precision = SourcePrecision::k8);
// A loaded photo prepared by `renderer` from whichever decoding it holds. Thread-safe.
SourceView PrepareProjectPhoto(Renderer& renderer, const Project& project, const ProjectPhoto& photo);

// The key of a prepared source: the photo's content and what the renderer adds.
SourceKey SourceKeyOf(const Renderer& renderer, const SourceKey& content, const Camera& camera,
                      const Rigid3d& cam_from_world);

struct PrepareReport {
  std::vector<std::string> names;  // the sources added, in source order
  size_t prepared = 0, cache_hits = 0;
  double megapixels = 0.0;  // of the photos prepared (not those found in the cache)
  double seconds = 0.0;     // loading, preparing and caching, wall
  ExposureEstimate exposure;  // Renderer::CompensateExposure, run after the sources are added
  CacheUsage pruned;          // other projects' entries removed to keep the cache's limit
};

// Adds every registered photograph of `project` except those named in `exclude` to `renderer`
// in model order. With the renderer's cache, a photo whose key (its file's and mask's bytes,
// camera, pose, proxy, options) is cached is only opened there; the others are decoded (8-bit
// sRGB, or half floats where the renderer's SourceViewOptions::precision asks), prepared (a batch at a time within the memory budget) and written to the cache, which
// is then pruned to the store's cache limit (PruneCache; this project's entries stay). Throws
// InputError for a missing or unreadable photo, or one whose size differs from its camera's.
// Then compensates exposure (Renderer::CompensateExposure; with the cache, one file for the set
// of sources, so a second run and every shard read the estimate instead of making it).
PrepareReport AddProjectSources(const Project& project, const std::vector<std::string>& exclude,
                                Renderer* renderer);

}  // namespace vdtm
