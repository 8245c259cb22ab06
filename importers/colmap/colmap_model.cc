// A COLMAP model folder as a whole: format detection, reading the three files, cross-file
// validation, and atomic writing.
#include <fstream>
#include <unordered_map>
#include <unordered_set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "importers/colmap/colmap_io.h"

namespace vdtm {
namespace {

std::string FileName(const char* stem, ColmapFormat format) {
  return std::string(stem) + (format == ColmapFormat::kBinary ? ".bin" : ".txt");
}

std::ifstream OpenForReading(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw InputError(path.string(), "file not found; expected a COLMAP model file");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open for reading");
  return in;
}

InputLocation LocationOf(const std::filesystem::path& file, ColmapFormat format,
                         const EntryPositions* positions, size_t index) {
  InputLocation where{file.string(), -1, -1};
  if (positions != nullptr && index < positions->size()) {
    if (format == ColmapFormat::kText) {
      where.line = (*positions)[index];
    } else {
      where.byte_offset = (*positions)[index];
    }
  }
  return where;
}

}  // namespace

ColmapFormat DetectColmapFormat(const std::filesystem::path& model_dir) {
  std::error_code error;
  if (std::filesystem::is_regular_file(model_dir / "cameras.bin", error)) return ColmapFormat::kBinary;
  if (std::filesystem::is_regular_file(model_dir / "cameras.txt", error)) return ColmapFormat::kText;
  throw InputError(model_dir.string(),
                   "no COLMAP model here; expected cameras.bin or cameras.txt (with images and "
                   "points3D beside it)");
}

std::vector<std::string> ValidateReconstruction(const Reconstruction& reconstruction,
                                                const std::filesystem::path& model_dir,
                                                ColmapFormat format,
                                                const ModelPositions* positions) {
  const std::filesystem::path images_file = model_dir / FileName("images", format);
  const std::filesystem::path points_file = model_dir / FileName("points3D", format);
  std::unordered_set<uint32_t> camera_ids;
  for (const Camera& camera : reconstruction.cameras) camera_ids.insert(camera.camera_id);
  std::unordered_map<uint32_t, size_t> image_by_id;
  std::unordered_set<std::string> names;
  for (size_t i = 0; i < reconstruction.images.size(); ++i) {
    const Image& image = reconstruction.images[i];
    const InputLocation where =
        LocationOf(images_file, format, positions ? &positions->images : nullptr, i);
    if (!camera_ids.count(image.camera_id)) {
      throw InputError(where, "image " + std::to_string(image.image_id) + " (" + image.name +
                                  ") refers to camera " + std::to_string(image.camera_id) +
                                  ", which " + FileName("cameras", format) + " does not define");
    }
    if (!names.insert(image.name).second) {
      throw InputError(where, "duplicate image name '" + image.name + "'");
    }
    image_by_id.emplace(image.image_id, i);
  }

  std::vector<std::string> warnings;
  size_t mismatched = 0;
  for (size_t i = 0; i < reconstruction.points3D.size(); ++i) {
    const Point3D& point = reconstruction.points3D[i];
    for (const TrackElement& element : point.track) {
      const auto it = image_by_id.find(element.image_id);
      if (it == image_by_id.end()) {
        throw InputError(
            LocationOf(points_file, format, positions ? &positions->points3D : nullptr, i),
            "point " + std::to_string(point.point3D_id) + " has a track element in image " +
                std::to_string(element.image_id) + ", which " + FileName("images", format) +
                " does not define");
      }
      const Image& image = reconstruction.images[it->second];
      if (element.point2D_idx >= image.points2D.size()) {
        throw InputError(
            LocationOf(points_file, format, positions ? &positions->points3D : nullptr, i),
            "point " + std::to_string(point.point3D_id) + " refers to 2D point " +
                std::to_string(element.point2D_idx) + " of image " +
                std::to_string(element.image_id) + ", which has only " +
                std::to_string(image.points2D.size()));
      }
      if (image.points2D[element.point2D_idx].point3D_id != point.point3D_id) ++mismatched;
    }
  }
  if (mismatched > 0) {
    warnings.push_back(points_file.string() + ": " + std::to_string(mismatched) +
                       " track elements point at 2D points whose POINT3D_ID differs");
  }
  return warnings;
}

Reconstruction ReadReconstruction(const std::filesystem::path& model_dir,
                                  std::vector<std::string>* warnings) {
  return ReadReconstruction(model_dir, DetectColmapFormat(model_dir), warnings);
}

Reconstruction ReadReconstruction(const std::filesystem::path& model_dir, ColmapFormat format,
                                  std::vector<std::string>* warnings) {
  Reconstruction reconstruction;
  ModelPositions positions;
  const auto path_of = [&](const char* stem) { return model_dir / FileName(stem, format); };
  {
    const auto path = path_of("cameras");
    std::ifstream in = OpenForReading(path);
    reconstruction.cameras = format == ColmapFormat::kBinary
                                 ? ReadCamerasBinary(in, path.string(), &positions.cameras)
                                 : ReadCamerasText(in, path.string(), &positions.cameras);
  }
  {
    const auto path = path_of("images");
    std::ifstream in = OpenForReading(path);
    reconstruction.images = format == ColmapFormat::kBinary
                                ? ReadImagesBinary(in, path.string(), &positions.images)
                                : ReadImagesText(in, path.string(), &positions.images);
  }
  {
    const auto path = path_of("points3D");
    std::ifstream in = OpenForReading(path);
    reconstruction.points3D = format == ColmapFormat::kBinary
                                  ? ReadPoints3DBinary(in, path.string(), &positions.points3D)
                                  : ReadPoints3DText(in, path.string(), &positions.points3D);
  }
  std::vector<std::string> found =
      ValidateReconstruction(reconstruction, model_dir, format, &positions);
  if (warnings) warnings->insert(warnings->end(), found.begin(), found.end());
  reconstruction.RebuildIndex();
  return reconstruction;
}

void WriteReconstruction(const Reconstruction& reconstruction,
                         const std::filesystem::path& model_dir, ColmapFormat format) {
  std::error_code error;
  std::filesystem::create_directories(model_dir, error);
  if (error) throw InputError(model_dir.string(), "cannot create folder: " + error.message());
  const bool binary = format == ColmapFormat::kBinary;
  WriteFileAtomically(model_dir / FileName("cameras", format), [&](std::ostream& out) {
    binary ? WriteCamerasBinary(out, reconstruction.cameras)
           : WriteCamerasText(out, reconstruction.cameras);
  });
  WriteFileAtomically(model_dir / FileName("images", format), [&](std::ostream& out) {
    binary ? WriteImagesBinary(out, reconstruction.images)
           : WriteImagesText(out, reconstruction.images);
  });
  WriteFileAtomically(model_dir / FileName("points3D", format), [&](std::ostream& out) {
    binary ? WritePoints3DBinary(out, reconstruction.points3D)
           : WritePoints3DText(out, reconstruction.points3D);
  });
}

}  // namespace vdtm
