#include "synth/scene.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "core/error.h"
#include "synth/random.h"

namespace vdtm {

bool IsOccluderMaterial(SynthMaterial material) {
  return material == SynthMaterial::kTrunk || material == SynthMaterial::kFoliage;
}

namespace {

constexpr glm::dvec3 kUp{0.0, 0.0, 1.0};

// Collects triangles with their material; quads are oriented so that their normal matches the
// requested outward direction, which keeps the construction code free of winding bookkeeping.
class MeshBuilder {
 public:
  explicit MeshBuilder(SynthScene* scene, TriangleMesh* mesh) : scene_(scene), mesh_(mesh) {}

  void Quad(glm::dvec3 p0, glm::dvec3 p1, glm::dvec3 p2, glm::dvec3 p3, const glm::dvec3& normal,
            SynthMaterial material, int32_t opening = -1) {
    if (glm::dot(glm::cross(p1 - p0, p2 - p0), normal) < 0.0) {
      std::swap(p1, p3);
    }
    const uint32_t base = static_cast<uint32_t>(mesh_->vertices.size());
    mesh_->vertices.insert(mesh_->vertices.end(), {p0, p1, p2, p3});
    mesh_->faces.push_back({base, base + 1, base + 2});
    mesh_->faces.push_back({base, base + 2, base + 3});
    Record(material, opening, 2);
  }

  // An axis-aligned box; faces whose outward normal is listed in `skip` (e.g. the bottom on the
  // ground, the back against a wall) are left out because no ray can reach them.
  void Box(const glm::dvec3& lo, const glm::dvec3& hi, SynthMaterial material,
           std::initializer_list<glm::dvec3> skip = {}) {
    const auto skipped = [&](const glm::dvec3& n) {
      return std::any_of(skip.begin(), skip.end(), [&](const glm::dvec3& s) { return s == n; });
    };
    const auto corner = [&](int i) {
      return glm::dvec3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z);
    };
    struct Side {
      glm::dvec3 normal;
      int c[4];
    };
    static const Side kSides[6] = {
        {{-1, 0, 0}, {0, 2, 6, 4}}, {{1, 0, 0}, {1, 3, 7, 5}}, {{0, -1, 0}, {0, 1, 5, 4}},
        {{0, 1, 0}, {2, 3, 7, 6}},  {{0, 0, -1}, {0, 1, 3, 2}}, {{0, 0, 1}, {4, 5, 7, 6}},
    };
    const bool on_ground = lo.z <= 0.0;
    for (const Side& side : kSides) {
      if (skipped(side.normal) || (on_ground && side.normal.z < 0.0)) continue;
      Quad(corner(side.c[0]), corner(side.c[1]), corner(side.c[2]), corner(side.c[3]),
           side.normal, material);
    }
  }

  void Triangle(const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
                SynthMaterial material) {
    const uint32_t base = static_cast<uint32_t>(mesh_->vertices.size());
    mesh_->vertices.insert(mesh_->vertices.end(), {a, b, c});
    mesh_->faces.push_back({base, base + 1, base + 2});
    Record(material, -1, 1);
  }

 private:
  void Record(SynthMaterial material, int32_t opening, int count) {
    if (scene_ == nullptr) return;  // the proxy carries no materials
    for (int i = 0; i < count; ++i) {
      scene_->face_material.push_back(material);
      scene_->face_opening.push_back(opening);
    }
  }

  SynthScene* scene_;
  TriangleMesh* mesh_;
};

// A vertical wall: from `corner` along unit `u` for `length`, up to `height`; its outward normal is
// u x up. Wall coordinates (s along u, t up, depth d into the wall) map to world points.
struct Wall {
  glm::dvec3 corner;
  glm::dvec3 u;
  double length;
  double height;
  SynthMaterial material;

  glm::dvec3 Normal() const { return glm::cross(u, kUp); }
  glm::dvec3 At(double s, double t, double depth = 0.0) const {
    return corner + s * u + t * kUp - depth * Normal();
  }
};

struct Opening {
  double s0, s1, t0, t1;
  double depth;
  bool door;
};

// Window sills, pilasters and ledges are boxes given in wall coordinates; `protrusion` is how far
// they stand out of the wall plane.
void WallBox(MeshBuilder& builder, const Wall& wall, double s0, double s1, double t0, double t1,
             double protrusion, SynthMaterial material) {
  const glm::dvec3 a = wall.At(s0, t0, -protrusion);
  const glm::dvec3 b = wall.At(s1, t1, 0.0);
  builder.Box(glm::min(a, b), glm::max(a, b), material, {-wall.Normal()});
}

// The wall plane with rectangular holes, each hole a recess: four reveals and a back plane.
void AddWall(MeshBuilder& builder, SynthScene& scene, const Wall& wall,
             const std::vector<Opening>& openings) {
  std::vector<double> ss = {0.0, wall.length};
  std::vector<double> ts = {0.0, wall.height};
  for (const Opening& o : openings) {
    VDTM_CHECK(o.s0 > 0.0 && o.s1 < wall.length && o.t0 >= 0.0 && o.t1 < wall.height);
    ss.insert(ss.end(), {o.s0, o.s1});
    ts.insert(ts.end(), {o.t0, o.t1});
  }
  for (auto* v : {&ss, &ts}) {
    std::sort(v->begin(), v->end());
    v->erase(std::unique(v->begin(), v->end()), v->end());
  }
  const glm::dvec3 n = wall.Normal();
  for (size_t i = 0; i + 1 < ss.size(); ++i) {
    for (size_t j = 0; j + 1 < ts.size(); ++j) {
      const double sc = 0.5 * (ss[i] + ss[i + 1]);
      const double tc = 0.5 * (ts[j] + ts[j + 1]);
      const bool in_hole = std::any_of(openings.begin(), openings.end(), [&](const Opening& o) {
        return sc > o.s0 && sc < o.s1 && tc > o.t0 && tc < o.t1;
      });
      if (in_hole) continue;
      builder.Quad(wall.At(ss[i], ts[j]), wall.At(ss[i + 1], ts[j]), wall.At(ss[i + 1], ts[j + 1]),
                   wall.At(ss[i], ts[j + 1]), n, wall.material);
    }
  }
  for (const Opening& o : openings) {
    const double d = o.depth;
    const SynthMaterial reveal = SynthMaterial::kStone;
    builder.Quad(wall.At(o.s0, o.t0), wall.At(o.s0, o.t0, d), wall.At(o.s0, o.t1, d),
                 wall.At(o.s0, o.t1), wall.u, reveal);
    builder.Quad(wall.At(o.s1, o.t0), wall.At(o.s1, o.t0, d), wall.At(o.s1, o.t1, d),
                 wall.At(o.s1, o.t1), -wall.u, reveal);
    builder.Quad(wall.At(o.s0, o.t1), wall.At(o.s0, o.t1, d), wall.At(o.s1, o.t1, d),
                 wall.At(o.s1, o.t1), -kUp, reveal);
    if (o.t0 > 0.0) {
      builder.Quad(wall.At(o.s0, o.t0), wall.At(o.s0, o.t0, d), wall.At(o.s1, o.t0, d),
                   wall.At(o.s1, o.t0), kUp, reveal);
    }
    SynthOpening back;
    back.origin = wall.At(o.s0, o.t0, d);
    back.u_axis = wall.u;
    back.v_axis = kUp;
    back.width = o.s1 - o.s0;
    back.height = o.t1 - o.t0;
    const int32_t index = static_cast<int32_t>(scene.openings.size());
    scene.openings.push_back(back);
    builder.Quad(wall.At(o.s0, o.t0, d), wall.At(o.s1, o.t0, d), wall.At(o.s1, o.t1, d),
                 wall.At(o.s0, o.t1, d), n, o.door ? SynthMaterial::kDoor : SynthMaterial::kGlass,
                 index);
    if (!o.door) {
      WallBox(builder, wall, o.s0 - 0.08, o.s1 + 0.08, o.t0 - 0.12, o.t0, 0.12,
              SynthMaterial::kStone);
    }
  }
}

// Windows of width w centred at each s, spanning [t0, t1], recessed by `depth`.
void AddWindows(std::vector<Opening>* openings, std::initializer_list<double> centers, double w,
                double t0, double t1, double depth) {
  for (double c : centers) openings->push_back({c - 0.5 * w, c + 0.5 * w, t0, t1, depth, false});
}

// An icosphere (Loop-style midpoint subdivision of an icosahedron) with seeded radial jitter:
// a lumpy crown, cheap to trace, with a silhouette that changes with the viewpoint.
void AddCrown(MeshBuilder& builder, const glm::dvec3& center, double radius, int levels) {
  const double g = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<glm::dvec3> v = {{-1, g, 0}, {1, g, 0}, {-1, -g, 0}, {1, -g, 0},
                               {0, -1, g}, {0, 1, g}, {0, -1, -g}, {0, 1, -g},
                               {g, 0, -1}, {g, 0, 1}, {-g, 0, -1}, {-g, 0, 1}};
  for (auto& p : v) p = glm::normalize(p);
  std::vector<std::array<uint32_t, 3>> f = {
      {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    const auto midpoint = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(glm::normalize(v[a] + v[b]));
      const uint32_t id = static_cast<uint32_t>(v.size() - 1);
      mid.emplace(key, id);
      return id;
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (const auto& t : f) {
      const uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({t[1], bc, ab});
      next.push_back({t[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  std::vector<glm::dvec3> p(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    const double jitter = 0.85 + 0.3 * SynthUnit(SynthHash(0x7EEull, i));
    // Slightly flattened: crowns are wider than tall.
    p[i] = center + radius * jitter * glm::dvec3(v[i].x, v[i].y, 0.8 * v[i].z);
  }
  for (const auto& t : f) builder.Triangle(p[t[0]], p[t[1]], p[t[2]], SynthMaterial::kFoliage);
}

constexpr double kMainHeight = 7.5;   // of the main block's walls
constexpr double kAnnexHeight = 4.0;  // of the annex's walls

// Main block: x in [-6, 6], y in [-4, 4], z in [0, 7.5]; the front (-y) faces the sun.
void AddMainBlock(MeshBuilder& builder, SynthScene& scene) {
  const Wall front{{-6, -4, 0}, {1, 0, 0}, 12.0, kMainHeight, SynthMaterial::kBrick};
  const Wall back{{6, 4, 0}, {-1, 0, 0}, 12.0, kMainHeight, SynthMaterial::kBrick};
  const Wall left{{-6, 4, 0}, {0, -1, 0}, 8.0, kMainHeight, SynthMaterial::kBrick};
  const Wall right{{6, -4, 0}, {0, 1, 0}, 8.0, kMainHeight, SynthMaterial::kBrick};

  std::vector<Opening> o;
  AddWindows(&o, {1.5, 3.4, 8.6, 10.5}, 1.2, 0.9, 2.5, 0.25);
  AddWindows(&o, {1.5, 3.4, 6.0, 8.6, 10.5}, 1.2, 4.1, 5.9, 0.25);
  o.push_back({5.0, 7.0, 0.0, 2.7, 0.45, true});
  AddWall(builder, scene, front, o);
  o.clear();
  AddWindows(&o, {2.0, 4.6, 7.4, 10.0}, 1.4, 1.0, 2.5, 0.25);
  AddWindows(&o, {2.0, 4.6, 7.4, 10.0}, 1.4, 4.1, 5.9, 0.25);
  AddWall(builder, scene, back, o);
  o.clear();
  AddWindows(&o, {2.0, 6.0}, 1.2, 0.9, 2.5, 0.3);
  AddWindows(&o, {2.0, 4.0, 6.0}, 1.0, 4.1, 5.9, 0.3);
  AddWall(builder, scene, left, o);
  o.clear();
  // The annex covers y in [-3, 2] of this wall up to z = 4: only upper windows.
  AddWindows(&o, {2.0, 6.0}, 1.2, 4.6, 6.2, 0.3);
  AddWall(builder, scene, right, o);

  // Pilasters on the long façades, a string course between the floors, a two-step cornice.
  const std::vector<std::pair<const Wall*, std::vector<double>>> pilasters = {
      {&front, {0.25, 2.45, 4.5, 7.5, 9.55, 11.75}}, {&back, {0.25, 3.3, 6.0, 8.7, 11.75}}};
  for (const auto& [wall, centers] : pilasters) {
    for (double c : centers) {
      WallBox(builder, *wall, c - 0.25, c + 0.25, 0.0, 6.85, 0.15, SynthMaterial::kStone);
    }
  }
  builder.Box({-6.1, -4.1, 3.25}, {6.1, 4.1, 3.4}, SynthMaterial::kStone);
  builder.Box({-6.18, -4.18, 6.85}, {6.18, 4.18, 7.0}, SynthMaterial::kStone);
  builder.Box({-6.3, -4.3, 7.0}, {6.3, 4.3, 7.35}, SynthMaterial::kStone);
  builder.Quad({-6, -4, kMainHeight}, {6, -4, kMainHeight}, {6, 4, kMainHeight},
               {-6, 4, kMainHeight}, kUp, SynthMaterial::kRoof);
}

// Annex: x in [6, 10], y in [-3, 2], z in [0, 4]; its west wall is inside the main block.
void AddAnnex(MeshBuilder& builder, SynthScene& scene) {
  const Wall annex_front{{6, -3, 0}, {1, 0, 0}, 4.0, kAnnexHeight, SynthMaterial::kAnnexStone};
  const Wall annex_right{{10, -3, 0}, {0, 1, 0}, 5.0, kAnnexHeight, SynthMaterial::kAnnexStone};
  const Wall annex_back{{10, 2, 0}, {-1, 0, 0}, 4.0, kAnnexHeight, SynthMaterial::kAnnexStone};
  std::vector<Opening> o;
  AddWindows(&o, {2.0}, 1.6, 1.0, 2.8, 0.2);
  AddWall(builder, scene, annex_front, o);
  o.clear();
  AddWindows(&o, {1.4, 3.6}, 1.1, 1.0, 2.8, 0.2);
  AddWall(builder, scene, annex_right, o);
  o.clear();
  o.push_back({1.2, 2.4, 0.0, 2.4, 0.3, true});
  AddWall(builder, scene, annex_back, o);
  builder.Box({6.0, -3.15, 3.7}, {10.15, 2.15, 3.9}, SynthMaterial::kStone);
  builder.Quad({6, -3, kAnnexHeight}, {10, -3, kAnnexHeight}, {10, 2, kAnnexHeight},
               {6, 2, kAnnexHeight}, kUp, SynthMaterial::kRoof);
}

// A square of ground `half` either side of `center`.
void AddGround(MeshBuilder& b, const glm::dvec3& center, double half) {
  b.Quad({center.x - half, center.y - half, 0}, {center.x + half, center.y - half, 0},
         {center.x + half, center.y + half, 0}, {center.x - half, center.y + half, 0}, kUp,
         SynthMaterial::kGround);
}

// The tree, in front of the sunlit façade, between the front cameras and the door.
void AddTree(MeshBuilder& builder, SynthScene& scene) {
  const glm::dvec3 trunk{3.4, -10.5, 0.0};
  builder.Box(trunk + glm::dvec3(-0.18, -0.18, 0.0), trunk + glm::dvec3(0.18, 0.18, 3.6),
              SynthMaterial::kTrunk);
  scene.tree_crown_center = trunk + glm::dvec3(0.0, 0.0, 4.7);
  scene.tree_crown_radius = 1.8;
  AddCrown(builder, scene.tree_crown_center, scene.tree_crown_radius, 2);
}

}  // namespace

SynthScene BuildSynthScene() {
  SynthScene scene;
  MeshBuilder builder(&scene, &scene.mesh);
  AddMainBlock(builder, scene);
  AddAnnex(builder, scene);

  scene.building_min = {-6.3, -4.3, 0.0};
  scene.building_max = {10.15, 4.3, kMainHeight};
  const glm::dvec3 extent = scene.building_max - scene.building_min;
  scene.size = std::hypot(extent.x, extent.y);
  const glm::dvec3 center = 0.5 * (scene.building_min + scene.building_max);

  // Ground: far wider than the camera rings, so its edge stays near the horizon.
  constexpr double kGroundHalf = 120.0;
  AddGround(builder, center, kGroundHalf);
  AddTree(builder, scene);

  VDTM_CHECK(scene.face_material.size() == scene.mesh.faces.size());

  // Proxy: the two blocks as plain boxes (no relief) and the ground.
  MeshBuilder proxy(nullptr, &scene.proxy);
  proxy.Box({-6, -4, 0}, {6, 4, kMainHeight}, SynthMaterial::kBrick);
  proxy.Box({6, -3, 0}, {10, 2, kAnnexHeight}, SynthMaterial::kAnnexStone, {{-1, 0, 0}});
  // The proxy's ground covers the camera rings and a margin, not the far field: a proxy that
  // reaches the horizon would make its bounding box meaningless as the scene's extent.
  AddGround(proxy, center, 1.6 * scene.size);
  return scene;
}

}  // namespace vdtm
