#include "render_io/project_render.h"

#include <algorithm>
#include <optional>
#include <cmath>
#include <exception>

#include <Imath/half.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "core/allocator.h"
#include "core/error.h"
#include "core/stopwatch.h"
#include "geometry/pinhole.h"
#include "importers/image_io.h"

namespace vdtm {
namespace {

void CheckPhotoSize(const std::filesystem::path& path, int width, int height, const Camera& camera) {
  if (width != static_cast<int>(camera.width) || height != static_cast<int>(camera.height)) {
    throw InputError(path.string(), "photo is " + std::to_string(width) + "x" +
                                        std::to_string(height) + "; its camera " +
                                        std::to_string(camera.camera_id) + " is " +
                                        std::to_string(camera.width) + "x" +
                                        std::to_string(camera.height));
  }
}

// The model's images not named in `exclude`, in model order.
std::vector<const Image*> IncludedImages(const Reconstruction& model,
                                         const std::vector<std::string>& exclude) {
  std::vector<const Image*> images;
  for (const Image& image : model.images) {
    if (std::find(exclude.begin(), exclude.end(), image.name) == exclude.end()) {
      images.push_back(&image);
    }
  }
  return images;
}

}  // namespace

bool StoresWide(const Project& project, const Image& image, SourcePrecision precision) {
  if (precision == SourcePrecision::k8) return false;
  if (precision == SourcePrecision::k16) return true;
  return ReadImageHeader(project.ImagePath(image)).wide;
}

SourceKey ProjectPhotoContentKey(const Project& project, const Image& image, bool wide) {
  SourceKeyHasher hasher;
  hasher.AddFile(project.ImagePath(image));
  const std::filesystem::path mask = project.MaskPath(image);
  hasher.AddString(mask.empty() ? "no mask" : "mask");
  if (!mask.empty()) hasher.AddFile(mask);
  hasher.AddString(wide ? "half" : "srgb8");
  return hasher.Finish();
}

namespace {

// LoadProjectPhoto with its storage decided (StoresWide).
ProjectPhoto LoadProjectPhotoAs(const Project& project, const Image& image, bool wide) {
  ProjectPhoto loaded;
  loaded.image = &image;
  const std::filesystem::path path = project.ImagePath(image);
  loaded.content = ProjectPhotoContentKey(project, image, wide);
  const Camera& camera = project.model.CameraOf(image);
  if (!wide) {
    loaded.photo = ReadImageSrgb8(path);
    CheckPhotoSize(path, loaded.photo.width, loaded.photo.height, camera);
    loaded.validity = LoadValidity8(project, image, loaded.photo);
    return loaded;
  }
  loaded.wide = ReadImageHalfLinear(path);
  CheckPhotoSize(path, loaded.wide.width, loaded.wide.height, camera);
  // The mask and the reserved-blue test read the photo's 8-bit encoding (reserved_blue.h).
  Image8 srgb(loaded.wide.width, loaded.wide.height, 3);
  for (size_t i = 0; i < srgb.data.size(); ++i) srgb.data[i] = EncodeSrgb8(imath_half_to_float(loaded.wide.data[i]));
  loaded.validity = LoadValidity8(project, image, srgb);
  return loaded;
}

}  // namespace

ProjectPhoto LoadProjectPhoto(const Project& project, const Image& image, SourcePrecision precision) {
  return LoadProjectPhotoAs(project, image, StoresWide(project, image, precision));
}

SourceView PrepareProjectPhoto(Renderer& renderer, const Project& project, const ProjectPhoto& photo) {
  const Image& image = *photo.image;
  const Camera& camera = project.model.CameraOf(image);
  if (!photo.wide.empty()) {
    return renderer.PrepareSource(image.name, camera, image.cam_from_world, photo.wide, photo.validity);
  }
  return renderer.PrepareSource(image.name, camera, image.cam_from_world, photo.photo, photo.validity);
}

std::vector<ProjectPhoto> LoadProjectPhotos(const Project& project,
                                            const std::vector<std::string>& exclude,
                                            SourcePrecision precision) {
  const std::vector<const Image*> images = IncludedImages(project.model, exclude);
  std::vector<ProjectPhoto> loaded(images.size());
  std::vector<std::exception_ptr> errors(images.size());
  // Exceptions are caught inside the parallel region and rethrown after it, first one first.
  tbb::parallel_for(size_t{0}, images.size(), [&](size_t i) {
    try {
      loaded[i] = LoadProjectPhoto(project, *images[i], precision);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return loaded;
}

SourceKey SourceKeyOf(const Renderer& renderer, const SourceKey& content, const Camera& camera,
                      const Rigid3d& cam_from_world) {
  SourceKeyHasher hasher;
  hasher.AddValue(content);
  renderer.AddToKey(camera, cam_from_world, &hasher);
  return hasher.Finish();
}

namespace {

// Photos are prepared a batch at a time, in parallel, and added in model order. The batch is
// as large as the budget allows: a photo being prepared costs about kPrepareBytesPerPixel per
// pixel (8-bit photo, validity, colour levels, distance transform, depth map; twice the
// resampling buffers for a distorted camera); a wide photo (half floats) about
// kPrepareWideBytesPerPixel; a distorted camera's undistortion map adds kMapBytesPerPixel while
// its photos are prepared.
constexpr size_t kPrepareBytesPerPixel = 48;
constexpr size_t kPrepareWideBytesPerPixel = 64;
constexpr size_t kMapBytesPerPixel = 2 * sizeof(float);

// The pixels of the largest photo (at least 1).
size_t LargestPhoto(const Reconstruction& model, const std::vector<const Image*>& images) {
  size_t largest = 1;
  for (const Image* image : images) {
    const Camera& camera = model.CameraOf(*image);
    largest = std::max<size_t>(largest, camera.width * camera.height);
  }
  return largest;
}

// How many photos are prepared at once: one per thread, fewer when the budget is tight.
size_t BatchSize(size_t budget, size_t largest, size_t bytes_per_pixel) {
  size_t batch = std::max<size_t>(1, static_cast<size_t>(tbb::this_task_arena::max_concurrency()));
  if (budget > 0) batch = std::clamp<size_t>(budget / (2 * bytes_per_pixel * largest), 1, batch);
  return batch;
}

struct Item {
  SourceView view;
  std::optional<SourceKey> key;
  bool hit = false;
  std::exception_ptr error;
};

// One photo of a batch: read from the cache (a hit) or prepared, and then cached, where the
// store has a cache. Throws what loading the photo throws.
void PrepareItem(const Project& project, const Image& image, bool cached, Renderer* renderer,
                 Item* item_out) {
  Item& item = *item_out;
  const Camera& camera = project.model.CameraOf(image);
  const bool wide = StoresWide(project, image, renderer->options().source.precision);
  if (cached) {
    item.key = SourceKeyOf(*renderer, ProjectPhotoContentKey(project, image, wide), camera,
                           image.cam_from_world);
    item.view = renderer->ShellOf(image.name, camera, image.cam_from_world);
    std::string why;
    const std::filesystem::path file =
        SourceCachePath(renderer->store().options().cache_dir, *item.key);
    if (ReadSourceShell(file, *item.key, &item.view, &why)) {
      item.hit = true;
      return;
    }
  }
  const ProjectPhoto loaded = LoadProjectPhotoAs(project, image, wide);
  item.view = PrepareProjectPhoto(*renderer, project, loaded);
  if (cached) {
    WriteSourceFile(SourceCachePath(renderer->store().options().cache_dir, *item.key),
                    *item.key, item.view);
  }
}

// A prepared batch into the renderer, in order, counted in the report; its keys to `keys`.
void AddItems(std::vector<Item>* items, Renderer* renderer, PrepareReport* report,
              std::vector<SourceKey>* keys) {
  for (Item& item : *items) {
    report->names.push_back(item.view.name);
    if (item.key) keys->push_back(*item.key);
    if (item.hit) {
      ++report->cache_hits;
      renderer->AddCachedShell(std::move(item.view), *item.key);
    } else {
      ++report->prepared;
      report->megapixels += item.view.width() * static_cast<double>(item.view.height()) * 1e-6;
      renderer->AddPreparedSource(std::move(item.view), item.key);
    }
  }
}

}  // namespace

PrepareReport AddProjectSources(const Project& project, const std::vector<std::string>& exclude,
                                Renderer* renderer) {
  const Stopwatch stopwatch;
  const Reconstruction& model = project.model;
  const std::vector<const Image*> images = IncludedImages(model, exclude);
  PrepareReport report;
  const bool cached = renderer->store().has_cache();
  const size_t largest = LargestPhoto(model, images);
  const size_t budget = renderer->store().options().budget_bytes;
  // Any photo may be wide unless the precision rules it out.
  size_t per_pixel = renderer->options().source.precision == SourcePrecision::k8
                         ? kPrepareBytesPerPixel
                         : kPrepareWideBytesPerPixel;
  if (std::any_of(images.begin(), images.end(), [&](const Image* image) {
        return !IsPinholeModel(model.CameraOf(*image));
      })) {
    per_pixel += kMapBytesPerPixel;
  }
  const size_t batch = BatchSize(budget, largest, per_pixel);

  std::vector<SourceKey> keys;
  for (size_t first = 0; first < images.size(); first += batch) {
    const size_t count = std::min(batch, images.size() - first);
    // Room in the budget for the photos of this batch while they are prepared.
    if (budget > 0) renderer->store().Reserve(count * per_pixel * largest);
    // The maps of this batch's cameras only: one shared camera keeps its map, a camera per photo
    // does not keep one per photo.
    std::vector<const Camera*> cameras;
    for (size_t b = 0; b < count; ++b) cameras.push_back(&model.CameraOf(*images[first + b]));
    renderer->RetainUndistortionMaps(cameras);
    std::vector<Item> items(count);
    // Exceptions are caught inside the parallel region and rethrown after it, first one first.
    tbb::parallel_for(size_t{0}, count, [&](size_t b) {
      try {
        PrepareItem(project, *images[first + b], cached, renderer, &items[b]);
      } catch (...) {
        items[b].error = std::current_exception();
      }
    });
    for (const Item& item : items) {
      if (item.error) std::rethrow_exception(item.error);
    }
    AddItems(&items, renderer, &report, &keys);
    // The batch's scratch, freed, stays in the process for the next batch to reuse, whose fresh
    // pages would cost their faults and zeroing again (lund_door: 60-68 -> 57 ms per MP), where
    // the budget leaves the next batch its room beside it; after the last batch it leaves.
    const size_t next = std::min(batch, images.size() - first - count) * per_pixel * largest;
    if (next == 0 ||
        (budget > 0 && renderer->store().stats().resident_bytes + FreedHeapBytes() + next > budget)) {
      ReleaseFreedMemory();
    }
  }
  renderer->RetainUndistortionMaps({});
  report.seconds = stopwatch.Seconds();
  report.exposure = renderer->CompensateExposure(keys);
  const SourceStoreOptions& store = renderer->store().options();
  if (cached) report.pruned = PruneCache(store.cache_dir, store.cache_limit_bytes, keys);
  return report;
}

}  // namespace vdtm
