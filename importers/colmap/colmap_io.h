// COLMAP sparse models (cameras, images, points3D) in COLMAP 3.8's text and binary formats,
// read and written. Readers validate everything and throw InputError naming the file and the
// line (text) or byte offset (binary). Every reader has a stream overload (for tests) and a path
// overload that opens the file and delegates. Text I/O uses the classic "C" locale.
#pragma once

#include <filesystem>
#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include "scene/reconstruction.h"

namespace vdtm {

enum class ColmapFormat { kText, kBinary };

// Where each entry started in its file: a 1-based line (text) or a byte offset (binary), so that
// cross-file errors found after reading still name the place at fault.
using EntryPositions = std::vector<int64_t>;

// Stream readers: `name` is the file name used in error messages. Each value is checked as it is
// read (finite numbers, known camera models, parameter counts, non-zero quaternions, unique ids);
// slightly non-unit quaternions are normalised.
std::vector<Camera> ReadCamerasText(std::istream& in, const std::string& name,
                                    EntryPositions* positions = nullptr);
std::vector<Camera> ReadCamerasBinary(std::istream& in, const std::string& name,
                                      EntryPositions* positions = nullptr);
std::vector<Image> ReadImagesText(std::istream& in, const std::string& name,
                                  EntryPositions* positions = nullptr);
std::vector<Image> ReadImagesBinary(std::istream& in, const std::string& name,
                                    EntryPositions* positions = nullptr);
std::vector<Point3D> ReadPoints3DText(std::istream& in, const std::string& name,
                                      EntryPositions* positions = nullptr);
std::vector<Point3D> ReadPoints3DBinary(std::istream& in, const std::string& name,
                                        EntryPositions* positions = nullptr);

void WriteCamerasText(std::ostream& out, const std::vector<Camera>& cameras);
void WriteCamerasBinary(std::ostream& out, const std::vector<Camera>& cameras);
void WriteImagesText(std::ostream& out, const std::vector<Image>& images);
void WriteImagesBinary(std::ostream& out, const std::vector<Image>& images);
void WritePoints3DText(std::ostream& out, const std::vector<Point3D>& points);
void WritePoints3DBinary(std::ostream& out, const std::vector<Point3D>& points);

struct ModelPositions {
  EntryPositions cameras, images, points3D;
};

// Cross-file checks: images refer to existing cameras, tracks to existing images and 2D points.
// Throws InputError naming the file at fault (and the entry's line or byte offset when
// `positions` is given). Returns warnings for inconsistencies COLMAP itself tolerates (a 2D
// point whose point3D_id disagrees with the track that lists it).
std::vector<std::string> ValidateReconstruction(const Reconstruction& reconstruction,
                                                const std::filesystem::path& model_dir,
                                                ColmapFormat format,
                                                const ModelPositions* positions = nullptr);

// The format present in `model_dir` (cameras.bin or cameras.txt; .bin wins when both exist).
ColmapFormat DetectColmapFormat(const std::filesystem::path& model_dir);

// Reads and validates a model folder holding cameras/images/points3D in one format; the index
// is built. Warnings from ValidateReconstruction go to *warnings when given.
Reconstruction ReadReconstruction(const std::filesystem::path& model_dir,
                                  std::vector<std::string>* warnings = nullptr);
Reconstruction ReadReconstruction(const std::filesystem::path& model_dir, ColmapFormat format,
                                  std::vector<std::string>* warnings = nullptr);

// Writes all three files atomically into `model_dir` (created if missing).
void WriteReconstruction(const Reconstruction& reconstruction,
                         const std::filesystem::path& model_dir, ColmapFormat format);

}  // namespace vdtm
