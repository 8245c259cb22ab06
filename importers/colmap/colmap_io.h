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

// Stream readers: `name` is the file name used in error messages.
std::vector<Camera> ReadCamerasText(std::istream& in, const std::string& name);
std::vector<Camera> ReadCamerasBinary(std::istream& in, const std::string& name);
std::vector<Image> ReadImagesText(std::istream& in, const std::string& name);
std::vector<Image> ReadImagesBinary(std::istream& in, const std::string& name);
std::vector<Point3D> ReadPoints3DText(std::istream& in, const std::string& name);
std::vector<Point3D> ReadPoints3DBinary(std::istream& in, const std::string& name);

void WriteCamerasText(std::ostream& out, const std::vector<Camera>& cameras);
void WriteCamerasBinary(std::ostream& out, const std::vector<Camera>& cameras);
void WriteImagesText(std::ostream& out, const std::vector<Image>& images);
void WriteImagesBinary(std::ostream& out, const std::vector<Image>& images);
void WritePoints3DText(std::ostream& out, const std::vector<Point3D>& points);
void WritePoints3DBinary(std::ostream& out, const std::vector<Point3D>& points);

// Cross-file checks: images refer to existing cameras, tracks to existing images and 2D points,
// ids unique. Throws InputError naming `model_dir`'s file at fault.
void ValidateReconstruction(const Reconstruction& reconstruction,
                            const std::filesystem::path& model_dir, ColmapFormat format);

// The format present in `model_dir` (cameras.bin or cameras.txt; .bin wins when both exist).
ColmapFormat DetectColmapFormat(const std::filesystem::path& model_dir);

// Reads and validates a model folder holding cameras/images/points3D in one format.
Reconstruction ReadReconstruction(const std::filesystem::path& model_dir);
Reconstruction ReadReconstruction(const std::filesystem::path& model_dir, ColmapFormat format);

// Writes all three files atomically into `model_dir` (created if missing).
void WriteReconstruction(const Reconstruction& reconstruction,
                         const std::filesystem::path& model_dir, ColmapFormat format);

}  // namespace vdtm
