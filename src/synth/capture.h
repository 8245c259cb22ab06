// The capture around the synthetic scene: the camera, where the photographs and held-out views
// are taken from, and the sparse points a structure-from-motion run would produce from them.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/camera.h"
#include "geometry/rigid3.h"
#include "scene/reconstruction.h"
#include "synth/scene.h"
#include "synth/shading.h"
#include "synth/view_render.h"

namespace vdtm {

// World-to-camera pose of a camera at `eye` looking at `target`, image x to the right of the
// gaze and image y downwards (COLMAP's camera frame), for the scene's z-up world.
Rigid3d SynthLookAt(const glm::dvec3& eye, const glm::dvec3& target);

// The point the cameras aim at: the building's centre, a little below mid-height.
glm::dvec3 SynthTarget(const SynthScene& scene);

// Photographs as a person would take them walking around the building: a ring at eye level
// (~58% of the photos) and a higher ring (~42%), offset by half a step, all aimed at the building.
// `arc_deg` < 360: both rings cover only that arc of azimuths, centred on the front (a capture
// of one side of a building).
std::vector<Rigid3d> SynthPhotoPoses(const SynthScene& scene, int num_photos, double arc_deg = 360.0);

struct SynthHeldoutView {
  Rigid3d cam_from_world;
  bool on_ring = false;  // halfway between two neighbouring photos of one ring
};

// Novel views for evaluation: half on the photo rings (halfway between photos), half off them
// (closer, farther, higher, lower), never inside the building or the tree.
// Within the photos' arc when `arc_deg` < 360.
std::vector<SynthHeldoutView> SynthHeldoutPoses(const SynthScene& scene, int num_photos, int count,
                                                double arc_deg = 360.0);

// The synthetic camera (PINHOLE, SIMPLE_RADIAL or OPENCV) with a ~56 degree horizontal field of
// view and, for the distorted models, mild barrel distortion. VDTM_CHECKs the model is supported.
Camera MakeSynthCamera(CameraModelId model, int width, int height);

// Viewing rays at the pixel corners through Camera::CamFromImage (so distortion is rendered by
// the same maths that reads it). VDTM_CHECKs that undistortion converges everywhere.
SynthRayGrid MakeSynthRayGrid(const Camera& camera);

struct SynthPointOptions {
  int stride = 32;          // one candidate per stride x stride pixel block of each photo
  double min_cos = 0.15;    // observations at grazing angles (|cos| below this) are dropped
  double ground_radius = 17.0;  // ground points farther than this from the building are dropped
  uint64_t seed = 1;
};

// Adds points3D to `model` (cameras and images with exact poses already present): surface points
// of the building and the paved ground seen from a jittered grid of each photo's pixels, kept when
// visible (ray-cast, unoccluded, inside the image, not grazing) in at least two photos, with
// exact 2D observations appended to the images' points2D and colours of the diffuse shading.
void AddSynthPoints(const SynthShader& shader, const SynthScene& scene,
                    const SynthPointOptions& options, Reconstruction* model);

// Mean reprojection error of each point under the model's own cameras and poses (0 for the exact
// model; > 0 once poses or focal lengths have been perturbed).
void UpdateReprojectionErrors(Reconstruction* model);

}  // namespace vdtm
