// The synthetic world: a small two-part building whose true geometry carries the relief a proxy
// lacks (recessed windows and door, sills, a string course, a cornice, pilasters), a textured
// ground and a tree standing between some cameras and the front façade (thesis §6.1, §6.4:
// exactly what view-dependent texture mapping must hide). Units are metres with z up; the
// building stands on z = 0 around the origin. Everything else (camera rings, noise levels) is
// expressed relative to SynthScene::size, so the capture is scale-free.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "geometry/mesh.h"

namespace vdtm {

enum class SynthMaterial : uint8_t {
  kGround,
  kBrick,       // main block walls: brick over a stone plinth
  kStone,       // pilasters, sills, string course, cornices
  kAnnexStone,  // the annex: large rusticated blocks
  kRoof,
  kGlass,  // window back planes: frame and mullions diffuse, panes glossy
  kDoor,
  kTrunk,
  kFoliage,
};

// The tree's parts: masked in the photographs (or painted blue), absent from the proxy.
bool IsOccluderMaterial(SynthMaterial material);

// The back plane of a window or door recess, for its frame pattern. A point p on it has local
// coordinates a = dot(p - origin, u_axis) in [0, width] and b = dot(p - origin, v_axis) in
// [0, height].
struct SynthOpening {
  glm::dvec3 origin{0.0};
  glm::dvec3 u_axis{1.0, 0.0, 0.0};
  glm::dvec3 v_axis{0.0, 0.0, 1.0};
  double width = 0.0;
  double height = 0.0;
};

struct SynthScene {
  TriangleMesh mesh;  // the detailed true scene, tree included; faces oriented outwards
  std::vector<SynthMaterial> face_material;  // per mesh face
  std::vector<int32_t> face_opening;         // per mesh face: index into openings, or -1
  std::vector<SynthOpening> openings;
  TriangleMesh proxy;  // the coarse blocks and the ground only
  glm::dvec3 building_min{0.0};  // bounds of the building, cornices included
  glm::dvec3 building_max{0.0};
  glm::dvec3 tree_crown_center{0.0};
  double tree_crown_radius = 0.0;
  double size = 0.0;  // the building's horizontal diagonal: the scene's unit of scale
};

SynthScene BuildSynthScene();

}  // namespace vdtm
