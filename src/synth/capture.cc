#include "synth/capture.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <glm/gtc/quaternion.hpp>

#include "core/error.h"
#include "core/image.h"
#include "core/numbers.h"
#include "synth/random.h"

namespace vdtm {

namespace {

// Ring layout, in units of the scene size (the building's horizontal diagonal).
constexpr double kLowRadius = 1.0, kLowHeight = 1.7 / 18.6;  // eye level
constexpr double kHighRadius = 0.95, kHighHeight = 0.5;      // above the roof
constexpr double kFrontAzimuth = -90.0;                      // degrees; the front faces -y

int LowRingCount(int num_photos) { return std::max(1, (num_photos * 7 + 6) / 12); }

glm::dvec3 RingPoint(const SynthScene& scene, double azimuth_deg, double radius, double height) {
  const glm::dvec3 c = SynthTarget(scene);
  const double a = azimuth_deg * kPi / 180.0;
  return {c.x + radius * scene.size * std::cos(a), c.y + radius * scene.size * std::sin(a),
          height * scene.size};
}

// Azimuth of position i of a ring of n photos (fractional i: between photos). The low ring
// (`low`) starts at the front, the high one half a step later. A full ring spaces its photos
// 360/n apart; an arc centred on the front puts the low ring's first and last photos on its
// ends and the high ring's halfway between.
double RingAzimuth(double i, int n, bool low, double arc_deg) {
  if (arc_deg >= 360.0) return kFrontAzimuth + 360.0 * (i + (low ? 0.0 : 0.5)) / n;
  const double fraction = low ? (n > 1 ? i / (n - 1) : 0.5) : (i + 0.5) / n;
  return kFrontAzimuth + arc_deg * (fraction - 0.5);
}

}  // namespace

Rigid3d SynthLookAt(const glm::dvec3& eye, const glm::dvec3& target) {
  const glm::dvec3 forward = glm::normalize(target - eye);
  const glm::dvec3 right = glm::normalize(glm::cross(forward, glm::dvec3(0.0, 0.0, 1.0)));
  const glm::dvec3 down = glm::cross(forward, right);
  // Rows of cam_from_world's rotation are the camera axes in world coordinates.
  const glm::dmat3 world_from_cam(right, down, forward);  // columns
  Rigid3d pose;
  pose.rotation = glm::normalize(glm::quat_cast(glm::transpose(world_from_cam)));
  pose.translation = -(pose.rotation * eye);
  return pose;
}

glm::dvec3 SynthTarget(const SynthScene& scene) {
  const glm::dvec3 c = 0.5 * (scene.building_min + scene.building_max);
  return {c.x, c.y, 0.38 * (scene.building_max.z - scene.building_min.z)};
}

std::vector<Rigid3d> SynthPhotoPoses(const SynthScene& scene, int num_photos, double arc_deg) {
  VDTM_CHECK(num_photos >= 2 && arc_deg > 0.0 && arc_deg <= 360.0);
  const int low = std::min(LowRingCount(num_photos), num_photos - 1);
  const int high = num_photos - low;
  std::vector<Rigid3d> poses;
  const glm::dvec3 target = SynthTarget(scene);
  for (int i = 0; i < low; ++i) {
    poses.push_back(SynthLookAt(RingPoint(scene, RingAzimuth(i, low, true, arc_deg), kLowRadius, kLowHeight), target));
  }
  for (int i = 0; i < high; ++i) {
    poses.push_back(SynthLookAt(RingPoint(scene, RingAzimuth(i, high, false, arc_deg), kHighRadius, kHighHeight), target));
  }
  return poses;
}

std::vector<SynthHeldoutView> SynthHeldoutPoses(const SynthScene& scene, int num_photos,
                                                int count, double arc_deg) {
  const int low = std::min(LowRingCount(num_photos), num_photos - 1);
  const int high = num_photos - low;
  const glm::dvec3 target = SynthTarget(scene);
  std::vector<SynthHeldoutView> views;
  const int on_ring = (count + 1) / 2;
  for (int k = 0; k < on_ring; ++k) {
    // Spread over the rings, alternating low and high, each halfway between two photos.
    const bool is_low = k % 2 == 0;
    const int n = is_low ? low : high;
    const int slot = (k / 2 * 5 + 1) % n;
    // Halfway to the next photo of the ring (within an arc, never past its last photo).
    const double az = arc_deg >= 360.0 ? RingAzimuth(slot + 0.5, n, is_low, arc_deg)
                                       : RingAzimuth(slot % std::max(1, n - 1) + 0.5, n, is_low, arc_deg);
    const glm::dvec3 eye = is_low ? RingPoint(scene, az, kLowRadius, kLowHeight)
                                  : RingPoint(scene, az, kHighRadius, kHighHeight);
    views.push_back({SynthLookAt(eye, target), true});
  }
  for (int k = 0; k < count - on_ring; ++k) {
    // A low-discrepancy walk over azimuth (golden angle), radius and height; radii of at least
    // 0.75 scene sizes keep the camera outside the building and the tree crown.
    // Within a partial arc, the same walk over the arc's middle 80%.
    const double az = arc_deg >= 360.0
                          ? 30.0 + 137.50776 * k
                          : kFrontAzimuth + arc_deg * 0.8 * (std::fmod(0.5 + 0.381966 * k, 1.0) - 0.5);
    const double u = std::fmod(0.5 + 0.6180339887 * k, 1.0);
    const double v = std::fmod(0.25 + 0.7548776662 * k, 1.0);
    const double radius = 0.75 + 0.8 * u;
    const double height = 0.04 + 0.7 * v;
    // Off-ring views aim a little off the centre too, as a person framing a detail would.
    const glm::dvec3 aim = target + glm::dvec3(0.08 * scene.size * std::cos(az), 0.0,
                                               0.06 * scene.size * (v - 0.5));
    views.push_back({SynthLookAt(RingPoint(scene, az, radius, height), aim), false});
  }
  return views;
}

Camera MakeSynthCamera(CameraModelId model, int width, int height) {
  Camera camera;
  camera.camera_id = 1;
  camera.model = model;
  camera.width = static_cast<uint64_t>(width);
  camera.height = static_cast<uint64_t>(height);
  const double f = 0.95 * width;
  const double cx = 0.5 * width, cy = 0.5 * height;
  switch (model) {
    case CameraModelId::kPinhole:
      camera.params = {f, f, cx, cy};
      break;
    case CameraModelId::kSimpleRadial:
      camera.params = {f, cx, cy, -0.05};
      break;
    case CameraModelId::kOpenCV:
      // A slightly off-centre principal point and non-square pixels too, so that a reader that
      // ignores either is caught.
      camera.params = {f, 1.003 * f, cx + 0.004 * width, cy - 0.003 * height,
                       -0.07, 0.015, 0.0006, -0.0004};
      break;
    default:
      VDTM_CHECK_MSG(false, "synthetic camera model must be PINHOLE, SIMPLE_RADIAL or OPENCV");
  }
  return camera;
}

SynthRayGrid MakeSynthRayGrid(const Camera& camera) {
  SynthRayGrid grid;
  grid.width = static_cast<int>(camera.width);
  grid.height = static_cast<int>(camera.height);
  grid.corner_rays.reserve(static_cast<size_t>(grid.width + 1) * (grid.height + 1));
  for (int y = 0; y <= grid.height; ++y) {
    for (int x = 0; x <= grid.width; ++x) {
      const auto ray = camera.CamFromImage({static_cast<double>(x), static_cast<double>(y)});
      VDTM_CHECK_MSG(ray.has_value(), "undistortion failed at a pixel corner");
      grid.corner_rays.push_back(*ray);
    }
  }
  return grid;
}

namespace {

// A photo of the model as AddSynthPoints casts rays from it and observes points in it.
struct PointView {
  const Camera* camera;
  Rigid3d cam_from_world;
  glm::dvec3 center;
};

std::vector<PointView> PointViewsOf(const Reconstruction& model) {
  std::vector<PointView> views;
  for (const Image& image : model.images) {
    const Camera* camera = nullptr;
    for (const Camera& c : model.cameras) {
      if (c.camera_id == image.camera_id) camera = &c;
    }
    VDTM_CHECK(camera != nullptr);
    views.push_back({camera, image.cam_from_world, image.CenterInWorld()});
  }
  return views;
}

struct SurfacePoint {
  SynthSurface surface;
  glm::dvec3 p;  // on the true surface, in double precision
};

// What the ray from `view` through `pixel` meets, where a matcher would keep a point.
std::optional<SurfacePoint> SurfacePointAt(const SynthShader& shader, const SynthScene& scene,
                                           const SynthPointOptions& options,
                                           const glm::dvec3& center, const PointView& view,
                                           const Rigid3d& world_from_cam, const glm::dvec2& pixel) {
  const auto ray_in_cam = view.camera->CamFromImage(pixel);
  if (!ray_in_cam) return std::nullopt;
  const glm::dvec3 dir = world_from_cam.rotation * *ray_in_cam;
  const auto surface = shader.Trace({glm::vec3(view.center), glm::vec3(glm::normalize(dir))});
  if (!surface || IsOccluderMaterial(surface->material) ||
      surface->material == SynthMaterial::kGlass) {
    return std::nullopt;  // sky, the tree (masked), reflective panes: nothing a matcher keeps
  }
  // The float hit, refined in double on the face's plane, so the point lies on the true
  // surface to double precision (the ground's points have z = 0 exactly).
  const auto& face = scene.mesh.faces[surface->face];
  const glm::dvec3 v0 = scene.mesh.vertices[face[0]];
  const glm::dvec3 plane_normal = glm::normalize(glm::cross(
      scene.mesh.vertices[face[1]] - v0, scene.mesh.vertices[face[2]] - v0));
  const double denominator = glm::dot(plane_normal, dir);
  if (std::abs(denominator) < 1e-9 * glm::length(dir)) return std::nullopt;
  glm::dvec3 p = view.center + dir * (glm::dot(plane_normal, v0 - view.center) / denominator);
  if (surface->material == SynthMaterial::kGround) p.z = 0.0;
  if (surface->material == SynthMaterial::kGround &&
      glm::length(glm::dvec2(p - center)) > options.ground_radius) {
    return std::nullopt;
  }
  return SurfacePoint{*surface, p};
}

// The photos that see the surface point: its track (point2D indices still unset) and its pixel
// in each of them.
std::vector<TrackElement> TrackOf(const SynthShader& shader, const SynthPointOptions& options,
                                  const std::vector<PointView>& views, const Reconstruction& model,
                                  const SurfacePoint& hit, std::vector<glm::dvec2>* observations) {
  const glm::dvec3& p = hit.p;
  const glm::dvec3 normal(hit.surface.normal);
  std::vector<TrackElement> track;
  for (size_t j = 0; j < views.size(); ++j) {
    const PointView& other = views[j];
    const glm::dvec3 to_camera = other.center - p;
    const double distance = glm::length(to_camera);
    if (glm::dot(normal, to_camera) < options.min_cos * distance) continue;
    const auto xy = other.camera->ImageFromCam(other.cam_from_world * p);
    if (!xy || xy->x < 1.0 || xy->y < 1.0 || xy->x > other.camera->width - 1.0 ||
        xy->y > other.camera->height - 1.0) {
      continue;
    }
    // Unoccluded: nothing between the camera and a point 1 cm short of the surface.
    const SynthRay sight{glm::vec3(other.center), glm::vec3(-to_camera)};
    if (shader.Occludes(sight, static_cast<float>(1.0 - 0.01 / distance))) continue;
    track.push_back({model.images[j].image_id, 0});
    observations->push_back(*xy);
  }
  return track;
}

// The point with its colour, its observations appended to its images' points2D.
void AddPoint(Point3D point, const glm::vec3& colour, const std::vector<glm::dvec2>& observations,
              Reconstruction* model) {
  for (int c = 0; c < 3; ++c) {
    const float v = std::clamp(LinearToSrgb(colour[c]), 0.0f, 1.0f);
    point.color[c] = static_cast<uint8_t>(std::lround(v * 255.0f));
  }
  for (size_t k = 0; k < point.track.size(); ++k) {
    Image* image = nullptr;
    for (Image& im : model->images) {
      if (im.image_id == point.track[k].image_id) image = &im;
    }
    point.track[k].point2D_idx = static_cast<uint32_t>(image->points2D.size());
    image->points2D.push_back({observations[k], point.point3D_id});
  }
  model->points3D.push_back(std::move(point));
}

}  // namespace

void AddSynthPoints(const SynthShader& shader, const SynthScene& scene,
                    const SynthPointOptions& options, Reconstruction* model) {
  VDTM_CHECK(options.stride >= 1 && !model->cameras.empty());
  const glm::dvec3 center = 0.5 * (scene.building_min + scene.building_max);
  const std::vector<PointView> views = PointViewsOf(*model);

  uint64_t next_id = 1;
  for (size_t src = 0; src < views.size(); ++src) {
    const PointView& view = views[src];
    const int w = static_cast<int>(view.camera->width), h = static_cast<int>(view.camera->height);
    const Rigid3d world_from_cam = view.cam_from_world.Inverse();
    for (int gy = 0; gy < h / options.stride; ++gy) {
      for (int gx = 0; gx < w / options.stride; ++gx) {
        const uint64_t hash = SynthHash(options.seed, src, static_cast<uint64_t>(gy) * w + gx);
        const glm::dvec2 pixel((gx + 0.1 + 0.8 * SynthUnit(hash)) * options.stride,
                               (gy + 0.1 + 0.8 * SynthUnit(SynthMix64(hash))) * options.stride);
        const std::optional<SurfacePoint> hit =
            SurfacePointAt(shader, scene, options, center, view, world_from_cam, pixel);
        if (!hit) continue;
        Point3D point;
        std::vector<glm::dvec2> observations;
        point.track = TrackOf(shader, options, views, *model, *hit, &observations);
        if (point.track.size() < 2) continue;
        point.point3D_id = next_id++;
        point.xyz = hit->p;
        AddPoint(std::move(point), shader.DiffuseRadiance(hit->surface), observations, model);
      }
    }
  }
  model->RebuildIndex();
}

void UpdateReprojectionErrors(Reconstruction* model) {
  model->RebuildIndex();
  for (Point3D& point : model->points3D) {
    double sum = 0.0;
    for (const TrackElement& el : point.track) {
      const Image* image = model->FindImage(el.image_id);
      VDTM_CHECK(image != nullptr && el.point2D_idx < image->points2D.size());
      const auto xy = model->CameraOf(*image).ImageFromCam(image->cam_from_world * point.xyz);
      // A perturbed pose may put a point behind the camera; count it as far off.
      sum += xy ? glm::length(*xy - image->points2D[el.point2D_idx].xy)
                : static_cast<double>(model->CameraOf(*image).width);
    }
    point.error = point.track.empty() ? 0.0 : sum / static_cast<double>(point.track.size());
  }
}

}  // namespace vdtm
