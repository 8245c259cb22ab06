#include "video/frame_manifest.h"

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/fingerprint.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

constexpr const char* kManifestName = "flyaround.json";

std::vector<fs::path> SortedFiles(const fs::path& dir) {
  std::vector<fs::path> files;
  std::error_code error;
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error)) {
    if (it->is_regular_file(error)) files.push_back(it->path());
  }
  if (error) throw InputError(dir.string(), "cannot list: " + error.message());
  std::sort(files.begin(), files.end());
  return files;
}

// The first entry (depth-first, "inputs.photos" style) where `a` and `b` differ.
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b, const std::string& prefix) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {
      const std::string name = prefix.empty() ? key : prefix + "." + key;
      if (!b.contains(key)) return name;
      const std::string inner = FirstDifference(value, b[key], name);
      if (!inner.empty()) return inner;
    }
    for (const auto& [key, value] : b.items()) {
      if (!a.contains(key)) return prefix.empty() ? key : prefix + "." + key;
    }
    return "";
  }
  return a == b ? "" : (prefix.empty() ? "manifest" : prefix);
}

}  // namespace

nlohmann::json InputsFingerprint(const Project& project) {
  Fingerprint model, mesh, photos, masks;
  for (const fs::path& file : SortedFiles(project.paths.sparse_dir)) {
    model.Add(file.filename().string());
    model.AddFileContent(file);
  }
  if (!project.paths.mesh_path.empty()) mesh.AddFileContent(project.paths.mesh_path);
  for (const Image& image : project.model.images) {
    photos.Add(image.name);
    photos.AddFileStamp(project.ImagePath(image));
    const fs::path mask = project.MaskPath(image);
    masks.Add(mask.empty() ? std::string() : image.name);
    if (!mask.empty()) masks.AddFileStamp(mask);
  }
  return {{"model", model.Hex()}, {"mesh", mesh.Hex()}, {"photos", photos.Hex()}, {"masks", masks.Hex()}};
}

bool ClaimFramesFolder(const fs::path& frames_dir, const nlohmann::json& manifest, bool overwrite) {
  std::error_code error;
  fs::create_directories(frames_dir, error);
  if (error) throw InputError(frames_dir.string(), "cannot create frames folder: " + error.message());
  const fs::path file = frames_dir / kManifestName;
  const auto write_manifest = [&] {
    WriteFileAtomically(file, [&](std::ostream& out) { out << manifest.dump(2) << "\n"; });
  };
  if (fs::exists(file, error)) {
    std::ifstream in(file);
    nlohmann::json existing;
    try {
      existing = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception&) {
      if (!overwrite) throw InputError(file.string(), "unreadable manifest; remove it or use --overwrite");
    }
    const std::string differs = FirstDifference(manifest, existing, "");
    if (differs.empty()) return false;
    if (!overwrite) {
      const bool inputs = differs.rfind("inputs", 0) == 0;
      throw InputError(file.string(), std::string("the frames in this folder were rendered ") +
                                          (inputs ? "from other inputs" : "with other settings") +
                                          " (" + differs + " differs); use --overwrite to replace "
                                          "them, or another --frames-dir");
    }
    write_manifest();
    return true;
  }
  bool unknown_frames = false;
  for (const fs::path& other : SortedFiles(frames_dir)) {
    if (other.extension() != ".png" && other.extension() != ".PNG") continue;
    if (!overwrite) {
      throw InputError(frames_dir.string(),
                       "holds PNG files (" + other.filename().string() + ", ...) but no " +
                           kManifestName + ", so they cannot be verified as frames of this "
                           "render; use --overwrite to replace them, or another --frames-dir");
    }
    unknown_frames = true;
  }
  write_manifest();
  return unknown_frames;
}

}  // namespace vdtm
