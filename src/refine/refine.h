// Pose refinement (`vdtm refine`): polish the camera poses, and only as much of the intrinsics as
// the data asks for, so that the photographs agree with each other on the proxy.
//
//   1. frame       everything is re-centred on a reference camera's centre (exact for
//                  geo-registered scenes; every tolerance is relative, so scale-free);
//   2. align mesh  optional (--align-mesh): a similarity moving the proxy onto the sparse points,
//                  point-to-plane ICP with re-association (Chen & Medioni 1992);
//   3. samples     proxy points seen by >= 2 photos, on texture (surface_samples.h); a fraction is
//                  held out of the fit;
//   4. solve       Ceres, Levenberg-Marquardt with a Schur complement: first the sparse points
//                  alone, then reprojection residuals of the sparse points through the exact
//                  camera model (Cauchy loss) plus photometric
//                  residuals of the samples, each with a free colour (Zhou & Koltun 2014, "Color
//                  Map Optimization for 3D Reconstruction with Consumer Depth Cameras"), read
//                  from blurred grey pyramids coarse to fine (image_pyramid.h). Each term is
//                  divided by its residual count, so `photometric_weight` is the ratio of the two
//                  terms' totals whatever the number of points, samples or pixels. The default,
//                  0.02, lets the photometric term decide what the sparse points leave open
//                  (photos with few points, weak geometry) without pulling well-observed cameras
//                  towards the proxy's missing relief (on the synthetic capture, whose sparse
//                  observations are exact, weight 0.1 already costs a factor 4 in accuracy);
//   5. model       levels of freedom poses < poses + focal < all intrinsics; `auto_freedom` fits
//                  each in turn and keeps a richer level when, relative to the level kept before
//                  it, it improves the held-out photometric error or the sparse reprojection RMS
//                  by more than `auto_threshold` without worsening the held-out photometric error
//                  by more than that. The photometric score alone is blind where the proxy lacks
//                  the relief (a 2 % focal error moved it by 0.1 %, inside its noise, while the
//                  reprojection RMS fell 0.178 -> 0.006 px); the reprojection score alone would
//                  reward parameters that only fit the points.
//
// Gauge. The reprojection term alone is blind to a similarity of cameras and points together,
// and the datum is chosen so that the refined model stays in the frame of the proxy, which is
// the frame the user renders in (COLMAP's world, where the proxy was made from or aligned to the
// sparse points). With --fix-points the points hold that frame. Otherwise every level of freedom
// starts with a sparse-points-only solve in which the reference camera's pose is held and a
// second camera's centre moves on the sphere around it (ceres::SphereManifold), fixing the scale
// for the solver; then cameras and points move together by the similarity that maps the refined
// points back onto the input points, fitted robustly (Cauchy-reweighted Umeyama,
// similarity.h) over the points near the scene (within 10 median distances of its median point:
// a far point's depth is nearly free and would decide the fit). The points, not the cameras,
// because they are the reference the proxy was built on, there are hundreds to thousands of
// them, and a camera's pose error is what refinement corrects: restoring the datum from the noisy
// input cameras inherited their mean error, a similarity of 0.2-0.7 degrees on sample_project
// with 0.5 degree noise (issue 18), while the points' own noise averages out over their number
// and the few dragged by outlier observations are down-weighted. Only without usable points
// (fewer than 3 near ones) do the input camera centres define the datum instead. The
// photometric solves that follow need no held camera: the proxy, fixed, holds the frame (moving
// every camera rigidly changes where its samples project), but only weakly (its missing relief
// pulls the whole rig a little), so the datum is restored once more after them; `auto_freedom`
// scores each level before that last restoration. Sparse points are stepped in units of their
// distance from the cameras (ScaledPointManifold, cost_functions.h), so that points at
// infinity-like depth converge as near ones do.
// Rotations are unit quaternions on ceres::QuaternionManifold. A photo with too few constraints
// keeps its pose, with a warning naming it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "geometry/mesh.h"
#include "refine/similarity.h"
#include "scene/reconstruction.h"

namespace vdtm {

enum class RefineFreedom { kPoses = 0, kPosesFocal = 1, kAllIntrinsics = 2 };
const char* RefineFreedomName(RefineFreedom freedom);  // "poses", "poses+focal", "all-intrinsics"

struct RefineOptions {
  RefineFreedom freedom = RefineFreedom::kPoses;
  bool auto_freedom = false;  // try every level, keep the simplest that pays (see above)
  // Relative improvement of the held-out photometric RMS a richer level must bring.
  double auto_threshold = 0.005;
  bool fix_points = false;
  bool align_mesh = false;
  // Total photometric cost over total reprojection cost, each per residual; 0 turns it off.
  double photometric_weight = 0.02;
  // Scales of the Cauchy losses: pixels for reprojection, grey levels (0..1) for photometry.
  double reprojection_sigma_pixels = 1.0;
  double photometric_sigma = 0.02;
  int pyramid_levels = 3;          // coarse-to-fine levels (1 = full resolution only)
  double blur_sigma_pixels = 1.0;  // Gaussian blur of the finest level, pixels
  int max_samples = 10000;         // photometric surface samples (held-out ones included)
  double heldout_fraction = 0.2;
  int max_iterations = 15;  // per Ceres solve (5 on the coarse levels)
  // A photo needs this many sparse-point observations, or `min_photometric` photometric ones,
  // for its pose to be freed; at least 3 and 6 (a pose's 6 degrees of freedom), else Validate fails.
  int min_observations = 8;
  int min_photometric = 100;
  int num_threads = 0;  // 0: all hardware threads
  uint64_t seed = 1;

  bool Validate(std::string* why) const;
};

// One registered image's photo as the project loader decodes it (ProjectPhoto,
// render_io/project_render.h): 8-bit sRGB RGB at the camera's size, and its validity (1 byte per
// pixel, 1 = usable; null or empty for all-valid). Photos may be absent (null) when the
// photometric term is off. They are read only while the refinement prepares its photometric
// term (grey pyramids, surface samples); RefineMemoryBytes says what it holds.
struct RefinePhoto {
  const Image8* srgb = nullptr;
  const std::vector<uint8_t>* validity = nullptr;
};

// Peak bytes the photometric term holds besides the photos themselves, for `pixels` photo
// pixels in all on a proxy of `faces` faces: the grey pyramids (4 bytes per pixel, x 4/3) and,
// while surface samples are chosen, every photo prepared as a render source
// (SourceBytesPerPixel). The photos as loaded add 4 bytes per pixel (RGB + validity).
size_t RefineMemoryBytes(size_t pixels, size_t faces);

struct RefineResiduals {
  size_t reprojection_count = 0;
  double reprojection_rms_pixels = 0.0;
  double reprojection_median_pixels = 0.0;
  size_t photometric_count = 0;  // observations of fitted samples
  double photometric_rms = 0.0;  // grey levels, each sample's colour at its optimum (the mean)
  size_t heldout_count = 0;
  double heldout_rms = 0.0;
  // Robust held-out score: the mean Cauchy cost sigma^2 log(1 + (d / sigma)^2) of the deviations
  // d from each sample's mean, sigma = photometric_sigma; relief the proxy lacks, occluders and
  // highlights give large d whatever the poses, and this score is not dominated by them.
  double heldout_robust = 0.0;
};

struct RefineCameraChange {
  std::string name;
  uint32_t image_id = 0;
  bool fixed = false;  // left as it was: too few constraints
  std::string fixed_reason;
  int point_observations = 0;
  int photometric_observations = 0;
  double rotation_deg = 0.0;           // change of orientation
  double center_shift = 0.0;           // change of the centre, model units
  double center_shift_fraction = 0.0;  // ... as a fraction of the scene size
};

struct RefineStage {
  std::string label;  // e.g. "poses, level 2 (1/4)"
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::string termination;  // Ceres' termination type and message
  int residual_blocks = 0;
  double seconds = 0.0;
  double jacobian_seconds = 0.0, linear_solver_seconds = 0.0;  // Ceres' own split
};

struct RefineTrial {
  RefineFreedom freedom = RefineFreedom::kPoses;
  double heldout_rms = 0.0;
  double heldout_robust = 0.0;  // the score that decides (RefineResiduals::heldout_robust)
  double reprojection_rms_pixels = 0.0;
  double improvement = 0.0;  // of heldout_robust, relative to the level kept before it
  double reprojection_improvement = 0.0;  // of reprojection_rms_pixels, likewise
  bool kept = false;
};

// How far the sparse points moved (refined against input, both in the input's frame), over the
// points with observations. Model units; the fractions are of RefineReport::scene_size.
struct RefinePointChange {
  size_t count = 0;
  double median = 0.0, p95 = 0.0, max = 0.0;
  double median_fraction = 0.0, p95_fraction = 0.0, max_fraction = 0.0;
};

struct RefineReport {
  RefineFreedom freedom = RefineFreedom::kPoses;  // the level whose result was written
  std::vector<RefineTrial> trials;                // every level tried (one unless auto)
  std::vector<std::string> freed_parameters;      // e.g. "camera 1 (PINHOLE): fx fy"
  std::string gauge;
  // The last datum restoration: the points it was fitted on and their median distance from the
  // input's after it (model units); 0 points when the camera centres defined it.
  size_t datum_points = 0;
  double datum_median_residual = 0.0;
  RefinePointChange points;  // all zero with --fix-points
  RefineResiduals before, after;
  std::vector<RefineCameraChange> cameras;
  std::vector<RefineStage> stages;
  std::vector<std::string> warnings;
  size_t samples = 0, heldout_samples = 0;
  double scene_size = 0.0;
  bool mesh_aligned = false;
  Similarity3d aligned_from_mesh;  // applied to the proxy with --align-mesh
  double mesh_distance_before = 0.0, mesh_distance_after = 0.0;  // median point-to-proxy
  double seconds = 0.0;
};

// Why `input` cannot be refined, or empty: without 3D points seen by two images nothing anchors
// the poses (photometric agreement alone moved exact poses by degrees on the synthetic capture).
std::string RefineInputProblem(const Reconstruction& input);

// Refines `input` against `photos` (one per input.images entry) and `mesh` (may be null: the
// photometric term is then off). Writes the refined model to *output (same ids, order, tracks)
// and, with align_mesh, the moved proxy to *aligned_mesh (may be null otherwise). VDTM_CHECKs
// that the options validate.
RefineReport RefineReconstruction(const Reconstruction& input, const TriangleMesh* mesh,
                                  const std::vector<RefinePhoto>& photos,
                                  const RefineOptions& options, Reconstruction* output,
                                  TriangleMesh* aligned_mesh);

}  // namespace vdtm
