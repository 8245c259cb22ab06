// A COLMAP sparse reconstruction: cameras, registered images (poses, 2D points) and 3D points
// with their tracks. Entries are kept in file order so that a binary round trip is bit-exact.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include <glm/glm.hpp>

#include "geometry/camera.h"
#include "geometry/rigid3.h"

namespace vdtm {

inline constexpr uint64_t kInvalidPoint3DId = std::numeric_limits<uint64_t>::max();

struct Point2D {
  glm::dvec2 xy{0.0};                     // pixels, upper-left pixel centre at (0.5, 0.5)
  uint64_t point3D_id = kInvalidPoint3DId;  // kInvalidPoint3DId when not triangulated
};

struct Image {
  uint32_t image_id = 0;
  uint32_t camera_id = 0;
  std::string name;          // relative to the images folder, '/'-separated
  Rigid3d cam_from_world;    // COLMAP's pose: world -> camera
  std::vector<Point2D> points2D;

  glm::dvec3 CenterInWorld() const { return cam_from_world.Inverse().translation; }
  // Unit viewing direction (camera +z) in world coordinates.
  glm::dvec3 ViewDirectionInWorld() const;
};

struct TrackElement {
  uint32_t image_id = 0;
  uint32_t point2D_idx = 0;
};

struct Point3D {
  uint64_t point3D_id = 0;
  glm::dvec3 xyz{0.0};  // world
  std::array<uint8_t, 3> color{0, 0, 0};
  double error = 0.0;   // mean reprojection error, pixels
  std::vector<TrackElement> track;
};

class Reconstruction {
 public:
  std::vector<Camera> cameras;
  std::vector<Image> images;
  std::vector<Point3D> points3D;

  // Lookups by id; valid until the vectors change size (call RebuildIndex() after edits).
  void RebuildIndex();
  const Camera* FindCamera(uint32_t camera_id) const;
  const Image* FindImage(uint32_t image_id) const;
  const Image* FindImageByName(const std::string& name) const;
  const Point3D* FindPoint3D(uint64_t point3D_id) const;
  const Camera& CameraOf(const Image& image) const;  // VDTM_CHECKs the camera exists

 private:
  std::unordered_map<uint32_t, size_t> camera_index_;
  std::unordered_map<uint32_t, size_t> image_index_;
  std::unordered_map<std::string, size_t> image_name_index_;
  std::unordered_map<uint64_t, size_t> point_index_;
};

}  // namespace vdtm
