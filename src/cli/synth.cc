// `vdtm synth OUT`: write a synthetic capture with ground truth (see synth/synth.h for the layout).
#include <cstdio>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "geometry/camera_models.h"
#include "synth/synth.h"

namespace vdtm::cli {
namespace {

struct SynthCliOptions {
  SynthOptions synth;
  std::string out_dir;
  std::string size = "640x480";
  std::string camera_model = "PINHOLE";
};

int RunSynth(SynthCliOptions options) {
  int w = 0, h = 0;
  char tail = 0;
  if (std::sscanf(options.size.c_str(), "%dx%d%c", &w, &h, &tail) != 2) {
    throw InputError("--size", "expected WIDTHxHEIGHT, e.g. 640x480, got '" + options.size + "'");
  }
  options.synth.width = w;
  options.synth.height = h;
  const CameraModelInfo* model = FindCameraModel(options.camera_model);
  if (model == nullptr) {
    throw InputError("--camera-model", "unknown camera model '" + options.camera_model + "'");
  }
  options.synth.camera_model = model->id;
  std::string why;
  if (!options.synth.Validate(&why)) {
    std::fprintf(stderr, "vdtm synth: %s\n", why.c_str());
    return 2;
  }
  const SynthReport report = GenerateSyntheticCapture(options.synth, options.out_dir);
  std::printf("synth     %s\n", options.out_dir.c_str());
  std::printf("photos    %d (%dx%d %s), %zu masked by the tree, painted blue:", report.photos, w, h,
              options.camera_model.c_str(), report.masked_photos.size());
  for (const std::string& name : report.blue_photos) std::printf(" %s", name.c_str());
  std::printf("\nheld-out  %d views in truth/heldout\n", report.heldout);
  std::printf("points3D  %zu, mean track length %.2f\n", report.points, report.mean_track_length);
  std::printf("time      %.1f s\n", report.seconds);
  return 0;
}

}  // namespace

void RegisterSynth(CLI::App& app, Runner* runner) {
  auto options = std::make_shared<SynthCliOptions>();
  SynthOptions& s = options->synth;
  CLI::App* command = app.add_subcommand(
      "synth", "Write a synthetic capture with ground truth (photos, masks, COLMAP model, proxy, "
               "true mesh, held-out views) into a new folder");
  command->add_option("OUT", options->out_dir, "Output folder (must not exist or be empty)")
      ->required();
  command->add_option("--photos", s.num_photos, "Number of photographs (eye-level and high ring)")
      ->capture_default_str();
  command->add_option("--size", options->size, "Image size WIDTHxHEIGHT")->capture_default_str();
  command->add_option("--camera-model", options->camera_model,
                      "PINHOLE, SIMPLE_RADIAL or OPENCV (distortion is rendered)")
      ->capture_default_str();
  command->add_option("--pose-noise-deg", s.pose_noise_deg,
                      "Std. dev. of the rotation error in sparse/0, degrees (truth in truth/sparse/0)")
      ->capture_default_str();
  command->add_option("--pose-noise-frac", s.pose_noise_frac,
                      "Std. dev. of the camera-centre error per axis, as a fraction of the scene size")
      ->capture_default_str();
  command->add_option("--focal-error", s.focal_error,
                      "Relative error of the focal length written to sparse/0 (0.02 = 2% too long)")
      ->capture_default_str();
  command->add_option("--exposure-variation", s.exposure_variation,
                      "Per-photo exposure gains drawn uniformly in +-this many stops")
      ->capture_default_str();
  command->add_option("--white-balance-variation", s.white_balance_variation,
                      "Per-photo, per-channel gains drawn uniformly in +-this many stops on top "
                      "of the exposure (truth in truth/photos.txt)")
      ->capture_default_str();
  command->add_option("--arc", s.arc_deg,
                      "Degrees of azimuth the photos cover, centred on the front (360: all around)")
      ->capture_default_str();
  command->add_option("--seed", s.seed, "Random seed (same seed, same bytes)")->capture_default_str();
  command->add_flag("--binary", s.binary, "Write the COLMAP models as .bin instead of .txt");
  command->add_option("--samples", s.samples,
                      "Supersampling: N x N stratified samples per pixel")->capture_default_str();
  command->add_option("--heldout", s.num_heldout, "Number of held-out views")->capture_default_str();
  command->add_option("--blue", s.num_blue,
                      "Photos whose tree is painted pure blue (0,0,255) instead of masked")
      ->capture_default_str();
  command->callback([runner, options] { *runner = [options] { return RunSynth(*options); }; });
}

}  // namespace vdtm::cli
