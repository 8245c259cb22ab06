// `vdtm synth`: a synthetic capture with ground truth, written as a vdtm project.
//
//   OUT/images/<photo>.png        the photographs (8-bit sRGB)
//   OUT/masks/<photo>.png.png     COLMAP-convention masks: white = keep, black on the tree
//                                 (absent for the photos whose tree is painted pure blue instead)
//   OUT/sparse/0/                 the COLMAP model (text, or binary with `binary`); with pose noise
//                                 or focal error, the perturbed model
//   OUT/proxy.ply                 the coarse proxy: the two blocks and the ground, no relief
//   OUT/truth/scene.ply           the detailed true geometry (tree included)
//   OUT/truth/sparse/0/           the exact model (only when sparse/0 was perturbed)
//   OUT/truth/photos.txt          per photo: exposure gain, how the tree is marked, and the gain
//                                 of each channel (exposure times white balance)
//   OUT/truth/heldout/            held-out novel views as a COLMAP workspace (images/, sparse/0/)
//
// Same options and seed give identical bytes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/camera_models.h"

namespace vdtm {

struct SynthOptions {
  int num_photos = 24;
  int width = 640;
  int height = 480;
  CameraModelId camera_model = CameraModelId::kPinhole;
  double pose_noise_deg = 0.0;     // std. dev. of the rotation error written to sparse/0, degrees
  double pose_noise_frac = 0.0;    // std. dev. of the centre error per axis, fraction of scene size
  double focal_error = 0.0;        // relative error of the written focal length (0.02 = +2%)
  // Photo gains drawn uniformly in [-v, +v] stops, scaled to geometric mean 1 over the photos
  // (the held-out views, gain 1, are at the capture's mean exposure: what compensation keeps).
  double exposure_variation = 0.0;
  // White balance: each channel's gain drawn uniformly in [-v, +v] stops on top of the exposure,
  // scaled to geometric mean 1 per channel likewise.
  double white_balance_variation = 0.0;
  uint64_t seed = 1;
  bool binary = false;             // sparse models as .bin instead of .txt
  int samples = 3;                 // supersampling: samples x samples stratified per pixel
  int num_heldout = 8;
  int num_blue = 2;                // photos whose tree is painted (0, 0, 255) instead of masked
  double arc_deg = 360.0;          // the photos (and held-out views) cover this arc of azimuths

  // False with a reason when a value is out of range.
  bool Validate(std::string* why) const;
};

struct SynthReport {
  int photos = 0;
  int heldout = 0;
  size_t points = 0;
  double mean_track_length = 0.0;
  std::vector<std::string> blue_photos;
  std::vector<std::string> masked_photos;  // photos whose mask has black pixels
  double seconds = 0.0;
};

// Writes the capture into `out_dir`, which must not exist or be empty (InputError otherwise).
// VDTM_CHECKs options.Validate().
SynthReport GenerateSyntheticCapture(const SynthOptions& options,
                                     const std::filesystem::path& out_dir);

}  // namespace vdtm
