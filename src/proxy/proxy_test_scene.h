// A seeded synthetic capture for the proxy tests and benchmark: a box building on the ground with
// window recesses, a ring of cameras, measurement noise and outliers, placed in the world by an
// arbitrary similarity transform (COLMAP's frame has no preferred scale, position or up).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "proxy/proxy_geometry.h"
#include "proxy/proxy_points.h"

namespace vdtm::proxy_test {

struct SceneOptions {
  glm::dvec3 building{12.0, 8.0, 6.0};  // x, y, z extents, metres; stands on z = 0
  double wall_density = 20.0;           // points per square metre on walls and roof
  double ground_density = 5.0;
  double ground_radius = 16.0;
  double noise = 0.02;                  // metres, per axis
  double outlier_fraction = 0.08;
  double recess_depth = 0.25;           // window recesses on the -y wall (0: none)
  int windows = 6;
  uint64_t seed = 1;
  // Similarity world_from_scene: x_world = scale · R x + t.
  glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
  double scale = 1.0;
  glm::dvec3 translation{0.0};
  size_t target_points = 0;  // > 0: densities scaled to give about this many points
};

struct Scene {
  ProxyInput input;
  std::vector<Plane> true_faces;  // world: walls -x, +x, -y, +y, roof, ground (normals outward/up)
  double building_size = 0.0;     // world: diagonal of the building
  glm::dvec3 up{0.0};             // world
};

inline glm::dquat RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  glm::dquat q(normal(rng), normal(rng), normal(rng), normal(rng));
  return glm::normalize(q);
}

inline Scene MakeScene(const SceneOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  const glm::dvec3 half(0.5 * o.building.x, 0.5 * o.building.y, o.building.z);
  double density_scale = 1.0;
  if (o.target_points > 0) {
    const double walls = 2 * o.building.x * o.building.z + 2 * o.building.y * o.building.z +
                         o.building.x * o.building.y;
    const double ground = 3.14159 * o.ground_radius * o.ground_radius - o.building.x * o.building.y;
    density_scale = o.target_points * (1.0 - o.outlier_fraction) /
                    (walls * o.wall_density + ground * o.ground_density);
  }
  std::vector<glm::dvec3> cameras;
  for (int k = 0; k < 16; ++k) {
    const double a = 2 * 3.14159265 * k / 16;
    cameras.push_back({22 * std::cos(a), 22 * std::sin(a), 1.6});
  }
  for (int k = 0; k < 8; ++k) {
    const double a = 2 * 3.14159265 * (k + 0.5) / 8;
    cameras.push_back({18 * std::cos(a), 18 * std::sin(a), 8.0});
  }
  struct Sample {
    glm::dvec3 p;
    glm::dvec3 n;  // zero for outliers
  };
  std::vector<Sample> samples;
  auto poisson_count = [&](double expected) {
    std::poisson_distribution<int> poisson(std::max(expected, 1e-9));
    return poisson(rng);
  };
  // Walls: (normal axis, sign); each a rectangle on the box.
  for (int axis = 0; axis < 2; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const int other = 1 - axis;
      const double width = 2 * half[other], height = half.z;
      const int count = poisson_count(width * height * o.wall_density * density_scale);
      for (int k = 0; k < count; ++k) {
        glm::dvec3 p(0.0), n(0.0);
        n[axis] = sign;
        p[axis] = sign * half[axis];
        p[other] = (unit(rng) - 0.5) * width;
        p.z = unit(rng) * height;
        // Windows on the -y wall: two rows of recessed openings.
        if (o.recess_depth > 0 && axis == 1 && sign == -1 && o.windows > 0) {
          const int per_row = (o.windows + 1) / 2;
          const double spacing = width / per_row;
          const double s = p[other] + 0.5 * width;
          const double local = std::fmod(s, spacing) - 0.5 * spacing;
          const bool in_row = (p.z > 1.0 && p.z < 2.5) || (o.windows > per_row && p.z > 3.5 && p.z < 5.0);
          if (std::abs(local) < 0.6 && in_row) p[axis] += o.recess_depth;
        }
        samples.push_back({p, n});
      }
    }
  }
  {
    const int count = poisson_count(o.building.x * o.building.y * o.wall_density * density_scale);
    for (int k = 0; k < count; ++k)
      samples.push_back({{(unit(rng) - 0.5) * o.building.x, (unit(rng) - 0.5) * o.building.y, half.z}, {0, 0, 1}});
  }
  {
    const double area = 4 * o.ground_radius * o.ground_radius;
    const int count = poisson_count(area * o.ground_density * density_scale);
    for (int k = 0; k < count; ++k) {
      const glm::dvec3 p((unit(rng) * 2 - 1) * o.ground_radius, (unit(rng) * 2 - 1) * o.ground_radius, 0.0);
      if (glm::length(glm::dvec2(p)) > o.ground_radius) continue;
      if (std::abs(p.x) < half.x && std::abs(p.y) < half.y) continue;
      samples.push_back({p, {0, 0, 1}});
    }
  }
  const size_t surface_count = samples.size();
  const size_t outliers = static_cast<size_t>(o.outlier_fraction / (1 - o.outlier_fraction) * surface_count);
  for (size_t k = 0; k < outliers; ++k) {
    samples.push_back({{(unit(rng) * 2 - 1) * 20, (unit(rng) * 2 - 1) * 20, unit(rng) * 15}, {0, 0, 0}});
  }

  Scene scene;
  auto to_world = [&](const glm::dvec3& p) { return o.scale * (o.rotation * p) + o.translation; };
  for (const glm::dvec3& c : cameras) {
    // Cameras held roughly level: up within a few degrees of the scene's z.
    const glm::dvec3 tilt(0.05 * normal(rng), 0.05 * normal(rng), 1.0);
    scene.input.cameras.push_back({to_world(c), o.rotation * glm::normalize(tilt)});
  }
  for (const Sample& s : samples) {
    ProxyPoint point;
    const glm::dvec3 noisy = s.p + o.noise * glm::dvec3(normal(rng), normal(rng), normal(rng));
    point.position = to_world(noisy);
    glm::dvec3 toward(0.0);
    int seen = 0;
    for (const glm::dvec3& c : cameras) {
      if (glm::length(s.n) > 0 && glm::dot(s.n, c - s.p) <= 0) continue;
      toward += glm::normalize(c - s.p);
      ++seen;
    }
    if (seen > 0) point.toward_cameras = o.rotation * (toward / double(seen));
    const int track = 2 + static_cast<int>(unit(rng) * 7);
    const double error = 0.2 + unit(rng) * 0.6;
    point.weight = ProxyPointWeight(track, error, 0.5);
    scene.input.points.push_back(point);
  }
  auto face = [&](glm::dvec3 n, double offset) {
    const glm::dvec3 nw = o.rotation * n;
    return Plane{nw, o.scale * offset + glm::dot(nw, o.translation)};
  };
  scene.true_faces = {face({-1, 0, 0}, half.x), face({1, 0, 0}, half.x), face({0, -1, 0}, half.y),
                      face({0, 1, 0}, half.y), face({0, 0, 1}, half.z), face({0, 0, 1}, 0.0)};
  scene.building_size = o.scale * glm::length(o.building);
  scene.up = o.rotation * glm::dvec3(0, 0, 1);
  return scene;
}

}  // namespace vdtm::proxy_test
