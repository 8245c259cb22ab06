#include "web/export_web.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <ostream>

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "core/image_cv.h"
#include "core/stopwatch.h"
#include "importers/image_io.h"
#include "render_io/project_render.h"
#include "render/renderer.h"
#include "web/web_assets.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// The site's smallest photos: below this the blend has nothing left to show.
constexpr int kMinPhotoSize = 64;

struct EncodedPhoto {
  PinholeIntrinsics intrinsics;  // of the exported size
  std::vector<unsigned char> color_jpeg, feather_png;
};

// The prepared photo (colour level 0: sRGB with the feather in alpha) fitted within
// `max_side`, encoded as a colour JPEG and a grey feather PNG. Downscaling averages the sRGB
// codes (cv::INTER_AREA), as the photos' own mip-maps do not: the viewer's colour at a reduced
// size differs from the renderer's by that much.
EncodedPhoto EncodePhoto(const SourceView& view, int max_side, int quality) {
  const TexelLevel& level = view.color[0];
  VDTM_CHECK(level.resident());
  EncodedPhoto out;
  out.intrinsics = view.camera.intrinsics.FitWithin(max_side);
  const cv::Mat rgba = MatView(level.data(), level.width, level.height);
  cv::Mat fitted = rgba;
  if (out.intrinsics.width != level.width || out.intrinsics.height != level.height) {
    cv::resize(rgba, fitted, cv::Size(out.intrinsics.width, out.intrinsics.height), 0, 0,
               cv::INTER_AREA);
  }
  Image8 color(fitted.cols, fitted.rows, 3), feather(fitted.cols, fitted.rows, 1);
  for (int y = 0; y < fitted.rows; ++y) {
    const uint8_t* row = fitted.ptr<uint8_t>(y);
    for (int x = 0; x < fitted.cols; ++x) {
      const size_t i = static_cast<size_t>(y) * fitted.cols + x;
      std::memcpy(&color.data[3 * i], &row[4 * x], 3);
      feather.data[i] = row[4 * x + 3];
    }
  }
  out.color_jpeg = EncodeImage8(color, ".jpg", quality, view.name);
  out.feather_png = EncodeImage8(feather, ".png", 0, view.name);
  return out;
}

void WriteBytes(const fs::path& path, const void* data, size_t size) {
  WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  });
}

std::vector<unsigned char> ProxyBytes(const LocalMesh& mesh) {
  std::vector<unsigned char> bytes(8 + 8 + 12 * mesh.vertices.size() + 12 * mesh.faces.size());
  std::memcpy(bytes.data(), "VDTMPRX1", 8);
  const uint32_t counts[2] = {static_cast<uint32_t>(mesh.vertices.size()),
                              static_cast<uint32_t>(mesh.faces.size())};
  std::memcpy(&bytes[8], counts, 8);  // the viewer reads little-endian, as x86 and ARM store
  std::memcpy(&bytes[16], mesh.vertices.data(), 12 * mesh.vertices.size());
  std::memcpy(&bytes[16 + 12 * mesh.vertices.size()], mesh.faces.data(), 12 * mesh.faces.size());
  return bytes;
}

nlohmann::json PhotoJson(const SourceView& view, const PinholeIntrinsics& k, size_t index) {
  const std::string stem = Format("%03zu", index);
  nlohmann::json rotation = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) rotation.push_back(view.camera.rotation[c][r]);  // row-major
  }
  const glm::vec3& t = view.camera.translation;
  const glm::vec3& c = view.camera.center;
  return {{"name", view.name},
          {"color", std::string("photos/") + stem + ".jpg"},
          {"feather", std::string("photos/") + stem + "_w.png"},
          {"width", k.width}, {"height", k.height},
          {"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy},
          {"cam_from_local_rotation", rotation},
          {"cam_from_local_translation", {t.x, t.y, t.z}},
          {"center", {c.x, c.y, c.z}}};
}

SourceView PrepareWebPhoto(const Project& project, const Image& image, Renderer& renderer) {
  const ProjectPhoto photo = LoadProjectPhoto(project, image);
  return renderer.PrepareSource(image.name, project.model.CameraOf(image), image.cam_from_world,
                                photo.photo, photo.validity);
}

// The viewer's own files and the proxy, whose bytes count against the budget too.
// Returns those bytes, with room for scene.json.
size_t WriteFixedFiles(const fs::path& out_dir, const Renderer& renderer, size_t photos) {
  fs::create_directories(out_dir / "photos");
  size_t fixed_bytes = 0;
  for (const WebAsset& asset : WebAssets()) {
    WriteBytes(out_dir / asset.name, asset.data, asset.size);
    fixed_bytes += asset.size;
  }
  const std::vector<unsigned char> proxy = ProxyBytes(renderer.mesh());
  WriteBytes(out_dir / "proxy.bin", proxy.data(), proxy.size());
  fixed_bytes += proxy.size() + 4096 * photos;  // scene.json
  return fixed_bytes;
}

// The photo size: as asked, or the largest whose first photo, times the count, fits.
int ChoosePhotoSide(const Project& project, Renderer& renderer, const fs::path& out_dir,
                    const WebExportOptions& options, size_t fixed_bytes) {
  const std::vector<Image>& images = project.model.images;
  int native = 0;
  for (const Image& image : images) {
    const PinholeIntrinsics k = IdealPinholeOf(project.model.CameraOf(image));
    native = std::max({native, k.width, k.height});
  }
  int side = options.photo_size > 0 ? std::min(options.photo_size, native) : native;
  if (options.photo_size == 0) {
    const SourceView first = PrepareWebPhoto(project, images[0], renderer);
    for (int attempt = 0; attempt < 6; ++attempt) {
      const EncodedPhoto probe = EncodePhoto(first, side, options.jpeg_quality);
      const double per_photo = static_cast<double>(probe.color_jpeg.size() + probe.feather_png.size());
      const double room = static_cast<double>(options.budget_bytes) - static_cast<double>(fixed_bytes);
      // 10% margin: other photos may compress worse than the first.
      const double fits = room / (1.1 * per_photo * images.size());
      if (fits >= 1.0) break;
      if (side <= kMinPhotoSize || room <= 0.0) {
        throw InputError(out_dir.string(), "the site cannot fit the size budget even with " +
                                               std::to_string(kMinPhotoSize) + "-pixel photos");
      }
      side = std::max(kMinPhotoSize, static_cast<int>(side * std::sqrt(fits) * 0.98));
    }
  }
  return side;
}

// Every photo fitted within `side` into photos/; returns their scene.json entries, and the
// largest exported size in the report.
std::vector<nlohmann::json> WritePhotos(const Project& project, Renderer& renderer,
                                        const fs::path& out_dir, const WebExportOptions& options,
                                        int side, WebExportReport* report_out) {
  const std::vector<Image>& images = project.model.images;
  WebExportReport& report = *report_out;
  std::vector<nlohmann::json> photos(images.size());
  std::vector<size_t> photo_bytes(images.size(), 0);
  std::mutex report_mutex;
  tbb::parallel_for(size_t{0}, images.size(), [&](size_t i) {
    const SourceView view = PrepareWebPhoto(project, images[i], renderer);
    const EncodedPhoto encoded = EncodePhoto(view, side, options.jpeg_quality);
    photos[i] = PhotoJson(view, encoded.intrinsics, i);
    WriteBytes(out_dir / photos[i]["color"].get<std::string>(), encoded.color_jpeg.data(),
               encoded.color_jpeg.size());
    WriteBytes(out_dir / photos[i]["feather"].get<std::string>(), encoded.feather_png.data(),
               encoded.feather_png.size());
    photo_bytes[i] = encoded.color_jpeg.size() + encoded.feather_png.size();
    std::lock_guard<std::mutex> lock(report_mutex);
    report.photo_width = std::max(report.photo_width, encoded.intrinsics.width);
    report.photo_height = std::max(report.photo_height, encoded.intrinsics.height);
  });
  return photos;
}

nlohmann::json SceneJson(const Renderer& renderer, const RenderOptions& render,
                         const std::vector<nlohmann::json>& photos) {
  const LocalMesh& mesh = renderer.mesh();
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (const glm::vec3& v : mesh.vertices) {
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  const glm::dvec3 origin = renderer.frame().origin;
  return {
      {"format", "vdtm-web 1"},
      {"origin", {origin.x, origin.y, origin.z}},
      {"bounds", {{"min", {lo.x, lo.y, lo.z}}, {"max", {hi.x, hi.y, hi.z}}}},
      {"blend",
       {{"k", render.k},
        {"epsilon", render.epsilon},
        {"depth_bias_pixels", render.depth_bias_pixels},
        {"fitness", render.fitness == FitnessMetric::kThesis ? "thesis" : "angle"},
        {"full_slot_feather", kFullSlotFeather}}},
      {"photos", photos}};
}

}  // namespace

bool WebExportOptions::Validate(std::string* why) const {
  if (photo_size != 0 && photo_size < kMinPhotoSize) {
    *why = "photo size must be 0 (automatic) or at least " + std::to_string(kMinPhotoSize);
    return false;
  }
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    *why = "JPEG quality must be within 1..100";
    return false;
  }
  return render.Validate(why);
}

WebExportReport ExportWebSite(const Project& project, const fs::path& out_dir,
                              const WebExportOptions& options) {
  const Stopwatch stopwatch;
  std::string why;
  VDTM_CHECK_MSG(options.Validate(&why), why);
  VDTM_CHECK(project.mesh.has_value());
  const std::vector<Image>& images = project.model.images;
  if (images.empty()) throw InputError(project.paths.sparse_dir.string(), "no registered photos to export");

  Renderer renderer(*project.mesh, options.render);
  const size_t fixed_bytes = WriteFixedFiles(out_dir, renderer, images.size());
  const int side = ChoosePhotoSide(project, renderer, out_dir, options, fixed_bytes);
  WebExportReport report;
  const std::vector<nlohmann::json> photos =
      WritePhotos(project, renderer, out_dir, options, side, &report);
  const std::string scene_text = SceneJson(renderer, options.render, photos).dump(1);
  WriteBytes(out_dir / "scene.json", scene_text.data(), scene_text.size());

  report.photos = static_cast<int>(images.size());
  for (const auto& entry : fs::recursive_directory_iterator(out_dir)) {
    if (entry.is_regular_file()) report.bytes += entry.file_size();
  }
  report.seconds = stopwatch.Seconds();
  return report;
}

}  // namespace vdtm
