#include "synth/synth.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include <glm/gtc/quaternion.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "core/numbers.h"
#include "importers/colmap/colmap_io.h"
#include "importers/image_io.h"
#include "importers/mesh/mesh_io.h"
#include "synth/bvh.h"
#include "synth/capture.h"
#include "synth/random.h"
#include "synth/scene.h"
#include "synth/shading.h"
#include "synth/view_render.h"

namespace vdtm {

namespace fs = std::filesystem;

bool SynthOptions::Validate(std::string* why) const {
  const auto fail = [&](const std::string& message) {
    if (why != nullptr) *why = message;
    return false;
  };
  if (num_photos < 4 || num_photos > 1000) return fail("--photos must be in [4, 1000]");
  if (width < 16 || height < 16 || width > 8192 || height > 8192) {
    return fail("--size must be between 16x16 and 8192x8192");
  }
  if (camera_model != CameraModelId::kPinhole && camera_model != CameraModelId::kSimpleRadial &&
      camera_model != CameraModelId::kOpenCV) {
    return fail("--camera-model must be PINHOLE, SIMPLE_RADIAL or OPENCV");
  }
  if (!(pose_noise_deg >= 0.0 && pose_noise_deg <= 30.0)) return fail("--pose-noise-deg must be in [0, 30]");
  if (!(pose_noise_frac >= 0.0 && pose_noise_frac <= 0.5)) return fail("--pose-noise-frac must be in [0, 0.5]");
  if (!(focal_error > -0.5 && focal_error < 0.5)) return fail("--focal-error must be in (-0.5, 0.5)");
  if (!(exposure_variation >= 0.0 && exposure_variation <= 3.0)) {
    return fail("--exposure-variation must be in [0, 3] stops");
  }
  if (!(white_balance_variation >= 0.0 && white_balance_variation <= 3.0)) {
    return fail("--white-balance-variation must be in [0, 3] stops");
  }
  if (samples < 1 || samples > 16) return fail("--samples must be in [1, 16]");
  if (num_heldout < 0 || num_heldout > 100) return fail("--heldout must be in [0, 100]");
  if (num_blue < 0 || num_blue > num_photos) return fail("--blue must be in [0, number of photos]");
  if (!(arc_deg >= 10.0 && arc_deg <= 360.0)) return fail("--arc must be in [10, 360] degrees");
  return true;
}

namespace {

// Seed streams, so that changing one option (say the number of held-out views) does not change
// the random values of another.
enum Stream : uint64_t { kPhotoPixels = 1, kHeldoutPixels, kPoints, kPoseNoise, kExposure, kWhiteBalance };

std::string PhotoName(int index, int count) {
  return Format(count <= 100 ? "photo_%02d.png" : "photo_%03d.png", index);
}

// Fraction of a coarse grid of primary rays that hit the tree: picks the photos to paint blue.
double OccluderFraction(const SynthShader& shader, const SynthRayGrid& rays, const Rigid3d& pose) {
  const Rigid3d world_from_cam = pose.Inverse();
  int hits = 0, total = 0;
  for (int y = 4; y < rays.height; y += 8) {
    for (int x = 4; x < rays.width; x += 8) {
      const glm::dvec3 d = world_from_cam.rotation * rays.At(x, y);
      const auto s = shader.Trace({glm::vec3(world_from_cam.translation), glm::vec3(glm::normalize(d))});
      hits += s && IsOccluderMaterial(s->material);
      ++total;
    }
  }
  return total > 0 ? static_cast<double>(hits) / total : 0.0;
}

void Perturb(const SynthOptions& options, double scene_size, Reconstruction* model) {
  SynthRng rng(SynthHash(options.seed, kPoseNoise));
  constexpr double kDegToRad = kPi / 180.0;
  for (Image& image : model->images) {
    glm::dvec3 axis(rng.Normal(), rng.Normal(), rng.Normal());
    const double angle = options.pose_noise_deg * kDegToRad * rng.Normal();
    const glm::dvec3 shift(rng.Normal(), rng.Normal(), rng.Normal());
    if (options.pose_noise_deg == 0.0 && options.pose_noise_frac == 0.0) continue;
    axis = glm::length(axis) > 0.0 ? glm::normalize(axis) : glm::dvec3(0.0, 0.0, 1.0);
    const glm::dvec3 center = image.CenterInWorld() + options.pose_noise_frac * scene_size * shift;
    image.cam_from_world.rotation =
        glm::normalize(glm::angleAxis(angle, axis) * image.cam_from_world.rotation);
    image.cam_from_world.translation = -(image.cam_from_world.rotation * center);
  }
  for (Camera& camera : model->cameras) {
    for (int i : GetCameraModel(camera.model).focal_idxs) {
      camera.params[static_cast<size_t>(i)] *= 1.0 + options.focal_error;
    }
  }
  UpdateReprojectionErrors(model);
}

// The output folder: new or empty, with its sub-folders made.
void MakeCaptureFolders(const fs::path& out_dir) {
  std::error_code ec;
  if (fs::exists(out_dir, ec)) {
    if (!fs::is_directory(out_dir, ec)) throw InputError(out_dir.string(), "exists and is not a folder");
    if (!fs::is_empty(out_dir, ec)) {
      throw InputError(out_dir.string(), "exists and is not empty; synth writes into a new folder");
    }
  }
  for (const char* sub : {"images", "masks", "sparse/0", "truth/heldout/images"}) {
    fs::create_directories(out_dir / sub, ec);
    if (ec) throw InputError((out_dir / sub).string(), "cannot create folder: " + ec.message());
  }
}

// Per photo: its exposure gain, and its gain per channel (exposure times white balance); each
// set of stops centred, so each set of gains has geometric mean 1.
struct PhotoGains {
  std::vector<float> exposure;
  std::vector<std::array<float, 3>> channels;
};
PhotoGains DrawPhotoGains(const SynthOptions& options, size_t photos) {
  const auto centered = [](std::vector<double> stops) {
    double mean = 0.0;
    for (double s : stops) mean += s / static_cast<double>(stops.size());
    for (double& s : stops) s -= mean;
    return stops;
  };
  SynthRng exposure_rng(SynthHash(options.seed, kExposure));
  std::vector<double> exposure_stops;
  for (size_t i = 0; i < photos; ++i) {
    exposure_stops.push_back(exposure_rng.Uniform(-1.0, 1.0) * options.exposure_variation);
  }
  exposure_stops = centered(exposure_stops);
  PhotoGains gains;
  for (double s : exposure_stops) gains.exposure.push_back(static_cast<float>(std::exp2(s)));
  SynthRng balance_rng(SynthHash(options.seed, kWhiteBalance));
  std::vector<double> balance_stops[3];
  for (size_t i = 0; i < photos; ++i) {
    for (std::vector<double>& c : balance_stops) {
      c.push_back(balance_rng.Uniform(-1.0, 1.0) * options.white_balance_variation);
    }
  }
  gains.channels.resize(photos);
  for (int c = 0; c < 3; ++c) {
    balance_stops[c] = centered(balance_stops[c]);
    for (size_t i = 0; i < photos; ++i) {
      gains.channels[i][c] = static_cast<float>(std::exp2(exposure_stops[i] + balance_stops[c][i]));
    }
  }
  return gains;
}

// Which photos get the tree painted blue: those where it covers most (at most num_blue of them,
// and only where it is in view); the others mask it.
std::vector<bool> BluePhotos(const SynthOptions& options, const SynthShader& shader,
                             const SynthRayGrid& rays, const std::vector<Rigid3d>& poses) {
  std::vector<double> occluder(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) occluder[i] = OccluderFraction(shader, rays, poses[i]);
  std::vector<size_t> order(poses.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return occluder[a] > occluder[b]; });
  std::vector<bool> blue(poses.size(), false);
  for (int k = 0; k < options.num_blue && occluder[order[k]] > 0.0; ++k) blue[order[k]] = true;
  return blue;
}

// Renders and writes every photo (its gains applied, the tree painted blue or masked) and its
// mask, noting the blue and masked photos in `report`.
void WritePhotos(const SynthOptions& options, const SynthShader& shader, const SynthRayGrid& rays,
                 const Reconstruction& truth, const PhotoGains& gains, const std::vector<bool>& blue,
                 const fs::path& out_dir, SynthReport* report) {
  for (size_t i = 0; i < truth.images.size(); ++i) {
    const Image& image = truth.images[i];
    SynthViewImages view = RenderSynthView(shader, rays, image.cam_from_world, options.samples,
                                           SynthHash(options.seed, kPhotoPixels, image.image_id));
    FloatImage photo = view.radiance;
    for (size_t p = 0; p < photo.data.size(); ++p) photo.data[p] *= gains.channels[i][p % 3];  // RGB
    FloatImage mask(photo.width, photo.height, 1, 1.0f);
    bool any_masked = false;
    for (int y = 0; y < photo.height; ++y) {
      for (int x = 0; x < photo.width; ++x) {
        // Any sample on the tree marks the whole pixel: its colour is partly the tree's.
        if (view.occluder.at(x, y) <= 0.0f) continue;
        any_masked = true;
        if (blue[i]) {
          photo.at(x, y, 0) = 0.0f;
          photo.at(x, y, 1) = 0.0f;
          photo.at(x, y, 2) = 1.0f;
        } else {
          mask.at(x, y) = 0.0f;
        }
      }
    }
    WriteImageLinear(out_dir / "images" / image.name, photo);
    if (blue[i]) {
      report->blue_photos.push_back(image.name);
    } else {
      WriteImageLinear(out_dir / "masks" / (image.name + ".png"), mask);
      if (any_masked) report->masked_photos.push_back(image.name);
    }
  }
}

// Held-out views: exact poses, no exposure change, the tree left in (it is part of the truth);
// their images and model under truth/heldout. Returns how many.
int WriteHeldoutViews(const SynthOptions& options, const SynthScene& scene, const SynthShader& shader,
                      const SynthRayGrid& rays, const Camera& camera, ColmapFormat format,
                      const fs::path& out_dir) {
  Reconstruction heldout;
  heldout.cameras.push_back(camera);
  const auto heldout_views = SynthHeldoutPoses(scene, options.num_photos, options.num_heldout, options.arc_deg);
  for (size_t k = 0; k < heldout_views.size(); ++k) {
    Image image;
    image.image_id = static_cast<uint32_t>(k + 1);
    image.camera_id = camera.camera_id;
    image.name = Format("heldout_%02zu_%s.png", k, heldout_views[k].on_ring ? "ring" : "free");
    image.cam_from_world = heldout_views[k].cam_from_world;
    const SynthViewImages view = RenderSynthView(
        shader, rays, image.cam_from_world, options.samples,
        SynthHash(options.seed, kHeldoutPixels, image.image_id));
    WriteImageLinear(out_dir / "truth/heldout/images" / image.name, view.radiance);
    heldout.images.push_back(std::move(image));
  }
  heldout.RebuildIndex();
  WriteReconstruction(heldout, out_dir / "truth/heldout/sparse/0", format);
  return static_cast<int>(heldout.images.size());
}

// truth/photos.txt: per photo its gains and what the tree is in it.
void WritePhotoTruth(const Reconstruction& truth, const PhotoGains& gains, const std::vector<bool>& blue,
                     const SynthReport& report, const fs::path& out_dir) {
  WriteFileAtomically(out_dir / "truth/photos.txt", [&](std::ostream& out) {
    out << "# Per photo: NAME EXPOSURE_GAIN TREE GAIN_R GAIN_G GAIN_B, where TREE is 'mask'\n"
           "# (masks/NAME.png is black on it), 'blue' (painted 0,0,255 in the photo) or 'absent'\n"
           "# (not in view), and GAIN_c is the linear gain of channel c: exposure times white\n"
           "# balance. Each set of gains has geometric mean 1 over the photos.\n";
    for (size_t i = 0; i < truth.images.size(); ++i) {
      const std::string& name = truth.images[i].name;
      const bool in_view = blue[i] || std::find(report.masked_photos.begin(),
                                                report.masked_photos.end(),
                                                name) != report.masked_photos.end();
      const std::string gain = Format("%.6f", gains.exposure[i]);
      const std::string channels = Format(" %.6f %.6f %.6f", gains.channels[i][0],
                                          gains.channels[i][1], gains.channels[i][2]);
      out << name << ' ' << gain << ' ' << (blue[i] ? "blue" : in_view ? "mask" : "absent")
          << channels << '\n';
    }
  });
}

}  // namespace

SynthReport GenerateSyntheticCapture(const SynthOptions& options, const fs::path& out_dir) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  VDTM_CHECK_MSG(options.Validate(&why), why);
  MakeCaptureFolders(out_dir);

  const SynthScene scene = BuildSynthScene();
  const SynthShader shader(scene);
  const Camera camera = MakeSynthCamera(options.camera_model, options.width, options.height);
  const SynthRayGrid rays = MakeSynthRayGrid(camera);
  const ColmapFormat format = options.binary ? ColmapFormat::kBinary : ColmapFormat::kText;

  // The exact model: one shared camera, photos on two rings.
  Reconstruction truth;
  truth.cameras.push_back(camera);
  const std::vector<Rigid3d> poses = SynthPhotoPoses(scene, options.num_photos, options.arc_deg);
  for (size_t i = 0; i < poses.size(); ++i) {
    Image image;
    image.image_id = static_cast<uint32_t>(i + 1);
    image.camera_id = camera.camera_id;
    image.name = PhotoName(static_cast<int>(i), options.num_photos);
    image.cam_from_world = poses[i];
    truth.images.push_back(std::move(image));
  }
  SynthPointOptions point_options;
  point_options.stride = std::max(8, options.width / 14);
  point_options.seed = SynthHash(options.seed, kPoints);
  AddSynthPoints(shader, scene, point_options, &truth);

  const std::vector<bool> blue = BluePhotos(options, shader, rays, poses);
  const PhotoGains gains = DrawPhotoGains(options, poses.size());
  SynthReport report;
  WritePhotos(options, shader, rays, truth, gains, blue, out_dir, &report);
  report.heldout = WriteHeldoutViews(options, scene, shader, rays, camera, format, out_dir);

  const bool perturbed = options.pose_noise_deg > 0.0 || options.pose_noise_frac > 0.0 ||
                         options.focal_error != 0.0;
  if (perturbed) {
    Reconstruction written = truth;
    Perturb(options, scene.size, &written);
    WriteReconstruction(written, out_dir / "sparse/0", format);
    WriteReconstruction(truth, out_dir / "truth/sparse/0", format);
  } else {
    WriteReconstruction(truth, out_dir / "sparse/0", format);
  }
  WritePly(out_dir / "proxy.ply", scene.proxy, PlyEncoding::kAscii);
  WritePly(out_dir / "truth/scene.ply", scene.mesh, PlyEncoding::kBinaryLittleEndian);
  WritePhotoTruth(truth, gains, blue, report, out_dir);

  report.photos = static_cast<int>(poses.size());
  report.points = truth.points3D.size();
  size_t observations = 0;
  for (const Point3D& p : truth.points3D) observations += p.track.size();
  report.mean_track_length =
      report.points > 0 ? static_cast<double>(observations) / static_cast<double>(report.points) : 0.0;
  report.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace vdtm
