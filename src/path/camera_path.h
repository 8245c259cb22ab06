// Camera paths for fly-arounds: a function from normalised time t in [0, 1] to a pinhole pose.
//   orbit    a full circle around the scene, radius, height and look-at point taken from the
//            photographs' cameras so the subject stays framed as the photos framed it
//   photos   a smooth spline through the source cameras in capture order (image name order):
//            centripetal Catmull-Rom positions (Yuksel, Schaefer, Keyser 2011, "Parameterization
//            and applications of Catmull-Rom curves"), rotations by SQUAD on the quaternion
//            sphere (Shoemake 1987)
//   FILE     keyframes from JSON (see ReadKeyframesJson), interpolated like `photos`
//   auto     (auto_path.h) the orbit when the cameras surround the subject, else an arc over
//            the azimuths the photos span, there and back
// Poses are COLMAP's cam_from_world (x right, y down, z forward).
#pragma once

#include <filesystem>
#include <istream>
#include <memory>
#include <string>
#include <vector>

#include "geometry/mesh.h"
#include "geometry/pinhole.h"
#include "geometry/rigid3.h"
#include "scene/reconstruction.h"

namespace vdtm {

struct PathPose {
  Rigid3d cam_from_world;
  double vertical_fov_deg = 50.0;
};

// The pinhole of a path pose for frames of `width` x `height` pixels (square pixels, centred).
PinholeIntrinsics FrameIntrinsics(const PathPose& pose, int width, int height);

class CameraPath {
 public:
  virtual ~CameraPath() = default;
  // t in [0, 1]; closed paths return to the start at t = 1.
  virtual PathPose At(double t) const = 0;
  virtual bool closed() const = 0;
  // Pose of frame i of n: closed paths do not repeat the first frame at the end.
  PathPose Frame(int i, int n) const;
};

struct Keyframe {
  double time = 0.0;                 // any increasing unit; normalised to [0, 1]
  glm::dvec3 center{0.0};            // camera centre, world
  glm::dquat world_from_cam{1, 0, 0, 0};
  double vertical_fov_deg = 50.0;
};

class KeyframePath : public CameraPath {
 public:
  // At least 2 keyframes with strictly increasing times (VDTM_CHECKed; readers validate).
  explicit KeyframePath(std::vector<Keyframe> keyframes);
  PathPose At(double t) const override;
  bool closed() const override { return false; }
  const std::vector<Keyframe>& keyframes() const { return keyframes_; }

 private:
  std::vector<Keyframe> keyframes_;
};

class OrbitPath : public CameraPath {
 public:
  OrbitPath(const glm::dvec3& look_at, const glm::dvec3& up, double radius, double height,
            double start_angle, double vertical_fov_deg);
  PathPose At(double t) const override;
  bool closed() const override { return true; }
  // Azimuth of `point` around the orbit's axis, in the convention At() uses.
  double AngleOf(const glm::dvec3& point) const;
  // The point at azimuth `angle` (radians, AngleOf's convention), `radius` from the axis and
  // `height` above look_at along up.
  glm::dvec3 PointAt(double angle, double radius, double height) const;

  const glm::dvec3& look_at() const { return look_at_; }
  const glm::dvec3& up() const { return up_; }
  double radius() const { return radius_; }
  double height() const { return height_; }

 private:
  glm::dvec3 look_at_, up_, axis_u_, axis_v_;
  double radius_, height_, start_angle_, vertical_fov_deg_;
};

// The scene's up direction: the mean of the cameras' up vectors (-y of each camera, in world).
glm::dvec3 EstimateUp(const Reconstruction& model);

// The point the photographs look at: least-squares closest point to all optical axes, or, when
// the axes are (nearly) parallel, the centre of `fallback_box`.
glm::dvec3 EstimateLookAt(const Reconstruction& model, const BoundingBox& fallback_box);

// Median vertical field of view of the photographs, degrees.
double MedianVerticalFov(const Reconstruction& model);

std::unique_ptr<OrbitPath> MakeOrbitPath(const Reconstruction& model, const BoundingBox& scene_box);
// Through the registered images sorted by name. Needs >= 2 images (throws InputError otherwise).
std::unique_ptr<KeyframePath> MakePhotosPath(const Reconstruction& model);

// JSON keyframes:
//   {"keyframes": [{"time": 0, "position": [x, y, z], "look_at": [x, y, z], "fov": 50}, ...],
//    "up": [x, y, z]}
// Each keyframe has "position" and either "look_at" (with the file's "up", default: the scene's)
// or "quaternion": [qw, qx, qy, qz] (COLMAP's cam_from_world rotation); "fov" is the vertical
// field of view in degrees (default: the photos' median); "time" defaults to the keyframe index.
// Errors name the file and what was expected.
std::unique_ptr<KeyframePath> ReadKeyframesJson(std::istream& in, const std::string& name,
                                                const glm::dvec3& default_up, double default_fov);
std::unique_ptr<KeyframePath> ReadKeyframesJson(const std::filesystem::path& path,
                                                const glm::dvec3& default_up, double default_fov);

}  // namespace vdtm
