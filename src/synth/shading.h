// Materials and lighting of the synthetic world: procedural albedo at several scales (stone
// blocks, bricks and mortar, window frames, grime), a sun with hard shadows plus sky ambient, and
// glossy windows whose reflection and highlight move with the viewpoint, the one non-Lambertian
// material, so that photographs from different directions disagree there (thesis §6.1).
// All radiance values are linear RGB; 1.0 is the white point of the photographs.
#pragma once

#include <optional>

#include <glm/glm.hpp>

#include "synth/bvh.h"
#include "synth/scene.h"

namespace vdtm {

struct SynthSurface {
  float t = 0.0f;
  uint32_t face = 0;
  glm::vec3 point{0.0f};   // world
  glm::vec3 normal{0.0f};  // unit, facing the incoming ray
  SynthMaterial material = SynthMaterial::kGround;
};

class SynthShader {
 public:
  // `scene` must outlive the shader. The ground is traced as a plane, the rest through a BVH:
  // one huge ground quad inside the BVH would inflate the boxes every ray has to enter.
  explicit SynthShader(const SynthScene& scene);

  // First surface along the ray, nullopt for the sky.
  std::optional<SynthSurface> Trace(const SynthRay& ray) const;

  // Whether any surface lies on the ray at t in (0, t_max).
  bool Occludes(const SynthRay& ray, float t_max) const;

  // Radiance arriving along the ray (towards its origin). `first` (optional) receives the first
  // surface hit, so the caller can tell occluder pixels apart.
  glm::vec3 Radiance(const SynthRay& ray, std::optional<SynthSurface>* first = nullptr) const;

  // View-independent colour of a surface point (albedo times sun and sky light): what a
  // reconstruction would store as the point's colour.
  glm::vec3 DiffuseRadiance(const SynthSurface& surface) const;

  glm::vec3 Albedo(const SynthSurface& surface) const;
  glm::vec3 Sky(const glm::vec3& direction) const;
  const glm::vec3& sun_direction() const { return sun_direction_; }

 private:
  glm::vec3 Shade(const SynthRay& ray, const SynthSurface& surface, int depth) const;
  glm::vec3 Irradiance(const SynthSurface& surface) const;
  // Window back planes: frame/mullions are diffuse paint; the panes reflect.
  bool IsPane(const SynthSurface& surface) const;

  std::optional<float> GroundHit(const SynthRay& ray) const;

  const SynthScene& scene_;
  SynthBvh bvh_;  // everything but the ground
  uint32_t ground_face_ = 0;
  glm::vec2 ground_min_{0.0f}, ground_max_{0.0f};  // the ground square at z = 0
  std::vector<glm::vec3> face_normals_;
  glm::vec3 sun_direction_;
  glm::vec3 sun_irradiance_;
  glm::vec3 building_center_;
};

}  // namespace vdtm
