#include "scene/reconstruction.h"

#include "core/error.h"

namespace vdtm {

glm::dvec3 Image::ViewDirectionInWorld() const {
  // The camera's +z axis in world coordinates is the third row of R (R^T e_z).
  return glm::normalize(glm::conjugate(cam_from_world.rotation) * glm::dvec3(0.0, 0.0, 1.0));
}

void Reconstruction::RebuildIndex() {
  camera_index_.clear();
  image_index_.clear();
  image_name_index_.clear();
  point_index_.clear();
  camera_index_.reserve(cameras.size());
  image_index_.reserve(images.size());
  image_name_index_.reserve(images.size());
  point_index_.reserve(points3D.size());
  for (size_t i = 0; i < cameras.size(); ++i) camera_index_.emplace(cameras[i].camera_id, i);
  for (size_t i = 0; i < images.size(); ++i) {
    image_index_.emplace(images[i].image_id, i);
    image_name_index_.emplace(images[i].name, i);
  }
  for (size_t i = 0; i < points3D.size(); ++i) point_index_.emplace(points3D[i].point3D_id, i);
}

const Camera* Reconstruction::FindCamera(uint32_t camera_id) const {
  const auto it = camera_index_.find(camera_id);
  return it == camera_index_.end() ? nullptr : &cameras[it->second];
}

const Image* Reconstruction::FindImage(uint32_t image_id) const {
  const auto it = image_index_.find(image_id);
  return it == image_index_.end() ? nullptr : &images[it->second];
}

const Image* Reconstruction::FindImageByName(const std::string& name) const {
  const auto it = image_name_index_.find(name);
  return it == image_name_index_.end() ? nullptr : &images[it->second];
}

const Point3D* Reconstruction::FindPoint3D(uint64_t point3D_id) const {
  const auto it = point_index_.find(point3D_id);
  return it == point_index_.end() ? nullptr : &points3D[it->second];
}

const Camera& Reconstruction::CameraOf(const Image& image) const {
  const Camera* camera = FindCamera(image.camera_id);
  VDTM_CHECK_MSG(camera != nullptr, "image " + image.name + " refers to camera " +
                                        std::to_string(image.camera_id) + " (not indexed)");
  return *camera;
}

}  // namespace vdtm
