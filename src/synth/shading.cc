#include "synth/shading.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "synth/random.h"

namespace vdtm {

namespace {

// Offset of secondary ray origins along the normal: well above float resolution at the scene's
// ~30 m extent (~2e-6 m), well below any geometric detail (>= 1 cm).
constexpr float kRayOffset = 1e-3f;

float Lattice(int x, int y, int z, uint32_t salt) {
  const uint64_t h = static_cast<uint64_t>(static_cast<uint32_t>(x) * 73856093u ^
                                           static_cast<uint32_t>(y) * 19349663u ^
                                           static_cast<uint32_t>(z) * 83492791u) ^
                     (static_cast<uint64_t>(salt) << 32);
  return SynthUnitF(SynthMix64(h));
}

// Trilinear value noise in [0, 1] with a C1 fade.
float ValueNoise(const glm::vec3& p, uint32_t salt) {
  const glm::vec3 f = glm::floor(p);
  const int x = static_cast<int>(f.x), y = static_cast<int>(f.y), z = static_cast<int>(f.z);
  glm::vec3 w = p - f;
  w = w * w * (3.0f - 2.0f * w);
  const auto l = [&](int dx, int dy, int dz) { return Lattice(x + dx, y + dy, z + dz, salt); };
  const float x00 = glm::mix(l(0, 0, 0), l(1, 0, 0), w.x);
  const float x10 = glm::mix(l(0, 1, 0), l(1, 1, 0), w.x);
  const float x01 = glm::mix(l(0, 0, 1), l(1, 0, 1), w.x);
  const float x11 = glm::mix(l(0, 1, 1), l(1, 1, 1), w.x);
  return glm::mix(glm::mix(x00, x10, w.y), glm::mix(x01, x11, w.y), w.z);
}

float Fbm(const glm::vec3& p, int octaves, uint32_t salt) {
  float sum = 0.0f, amplitude = 0.5f, norm = 0.0f;
  glm::vec3 q = p;
  for (int i = 0; i < octaves; ++i) {
    sum += amplitude * ValueNoise(q, salt + static_cast<uint32_t>(i));
    norm += amplitude;
    amplitude *= 0.5f;
    q *= 2.03f;
  }
  return sum / norm;
}

// Weathering blotches a few decimetres to metres across, with real contrast: the unique,
// non-repeating detail that feature matchers lock onto between views (bricks alone repeat).
float Stain(const glm::vec3& p, float frequency, uint32_t salt) {
  const float f = Fbm(p * frequency, 3, salt);
  const float x = std::clamp((f - 0.3f) / 0.4f, 0.0f, 1.0f);
  return 0.62f + 0.7f * x * x * (3.0f - 2.0f * x);
}

float CellRandom(int a, int b, uint32_t salt) { return Lattice(a, b, 0x51ED, salt); }

// Running-bond blocks in a plane (s along, t up): the pattern of bricks and ashlar alike.
// Returns whether (s, t) is on a joint, and the block's row/column for per-block colour.
bool Blocks(float s, float t, float length, float height, float joint, int* row, int* col) {
  const float r = std::floor(t / height);
  *row = static_cast<int>(r);
  const float shifted = s + ((*row & 1) ? 0.5f * length : 0.0f);
  const float c = std::floor(shifted / length);
  *col = static_cast<int>(c);
  const float fs = shifted - c * length;
  const float ft = t - r * height;
  return fs < joint || ft < joint;
}

// Plane coordinates of an axis-aligned face: horizontal faces use (x, y); vertical ones the
// horizontal axis along the face and z.
glm::vec2 FaceCoords(const glm::vec3& p, const glm::vec3& n) {
  if (std::abs(n.z) > 0.5f) return {p.x, p.y};
  if (std::abs(n.x) > std::abs(n.y)) return {p.y, p.z};
  return {p.x, p.z};
}

glm::vec3 Ashlar(const glm::vec2& st, const glm::vec3& p, float length, float height,
                 float joint, const glm::vec3& base, const glm::vec3& joint_colour,
                 uint32_t salt) {
  int row = 0, col = 0;
  const float speckle = 0.88f + 0.24f * ValueNoise(p * 4.0f, salt + 7);
  if (Blocks(st.x, st.y, length, height, joint, &row, &col)) return joint_colour * speckle;
  const float v = CellRandom(row, col, salt);
  const float tint = CellRandom(row, col, salt + 1);
  const glm::vec3 block = base * (0.78f + 0.4f * v) * glm::vec3(1.0f, 0.97f + 0.06f * tint, 0.95f + 0.1f * tint);
  return block * speckle;
}

glm::vec3 BrickAlbedo(const glm::vec3& p, const glm::vec3& n) {
  const glm::vec2 st = FaceCoords(p, n);
  // Large-scale weathering: darker low on the wall and in blotches a few metres wide.
  const float grime = Stain(p, 1.1f, 11) * (0.85f + 0.15f * std::min(1.0f, p.z / 2.0f));
  if (p.z < 0.8f) {
    return grime * Ashlar(st, p, 0.6f, 0.4f, 0.02f, {0.55f, 0.52f, 0.46f}, {0.3f, 0.29f, 0.27f}, 21);
  }
  int row = 0, col = 0;
  const float fine = 0.9f + 0.2f * ValueNoise(p * 4.0f, 13);
  if (Blocks(st.x, st.y, 0.25f, 0.085f, 0.014f, &row, &col)) {
    return grime * fine * glm::vec3(0.58f, 0.56f, 0.52f);
  }
  const float v = CellRandom(row, col, 17);
  const float hue = CellRandom(row, col, 19);
  glm::vec3 brick = glm::mix(glm::vec3(0.52f, 0.21f, 0.13f), glm::vec3(0.40f, 0.19f, 0.12f), hue);
  brick *= 0.76f + 0.42f * v;
  if (CellRandom(row, col, 23) < 0.08f) brick *= 0.55f;  // the odd over-fired brick
  return grime * fine * brick;
}

glm::vec3 StoneAlbedo(const glm::vec3& p, const glm::vec3& n) {
  const glm::vec3 base(0.72f, 0.68f, 0.6f);
  if (std::abs(n.z) > 0.5f) return base * (0.8f + 0.35f * Fbm(p * 3.0f, 2, 31));
  return (0.3f + 0.7f * Stain(p, 1.3f, 35)) * Ashlar(FaceCoords(p, n), p, 0.5f, 0.35f, 0.012f, base, {0.45f, 0.43f, 0.4f}, 33);
}

glm::vec3 AnnexAlbedo(const glm::vec3& p, const glm::vec3& n) {
  const float grime = Stain(p, 1.0f, 41);
  return grime * Ashlar(FaceCoords(p, n), p, 0.9f, 0.45f, 0.03f, {0.6f, 0.58f, 0.54f},
                        {0.22f, 0.21f, 0.2f}, 43);
}

glm::vec3 GroundAlbedo(const glm::vec3& p, const glm::vec3& center) {
  const float r = glm::length(glm::vec2(p.x - center.x, p.y - center.y));
  if (r > 17.0f) {
    // Grass: only coarse variation, so distant ground neither aliases nor bloats the PNGs.
    return glm::vec3(0.17f, 0.27f, 0.09f) * (0.7f + 0.6f * Fbm(p * 0.35f, 3, 51));
  }
  // Rows of flagstones of random length with random offsets: a regular grid would repeat
  // every 0.6 m and invite false matches between views.
  const float y = p.y + 100.0f;
  const int row = static_cast<int>(std::floor(y / 0.6f));
  const float length = 0.45f + 0.5f * CellRandom(row, 0, 54);
  const float x = p.x + 100.0f + 7.3f * CellRandom(row, 1, 54);
  const int col = static_cast<int>(std::floor(x / length));
  const float speckle = 0.9f + 0.2f * ValueNoise(p * 2.0f, 53);
  if (x - col * length < 0.025f || y - row * 0.6f < 0.025f) {
    return glm::vec3(0.2f, 0.19f, 0.17f) * speckle;
  }
  const float v = CellRandom(row, col, 55);
  const float warm = CellRandom(row, col, 57);
  return glm::mix(glm::vec3(0.5f, 0.48f, 0.44f), glm::vec3(0.56f, 0.47f, 0.38f), warm) *
         (0.75f + 0.45f * v) * speckle * Stain(p, 0.7f, 59);
}

std::vector<uint32_t> NonGroundFaces(const SynthScene& scene) {
  std::vector<uint32_t> faces;
  for (size_t i = 0; i < scene.face_material.size(); ++i) {
    if (scene.face_material[i] != SynthMaterial::kGround) faces.push_back(static_cast<uint32_t>(i));
  }
  return faces;
}

}  // namespace

SynthShader::SynthShader(const SynthScene& scene)
    : scene_(scene), bvh_(scene.mesh, NonGroundFaces(scene)) {
  bool have_ground = false;
  for (size_t i = 0; i < scene.face_material.size(); ++i) {
    if (scene.face_material[i] != SynthMaterial::kGround) continue;
    if (!have_ground) {
      ground_face_ = static_cast<uint32_t>(i);
      ground_min_ = glm::vec2(std::numeric_limits<float>::max());
      ground_max_ = -ground_min_;
    }
    have_ground = true;
    for (uint32_t v : scene.mesh.faces[i]) {
      const glm::dvec3& p = scene.mesh.vertices[v];
      VDTM_CHECK_MSG(p.z == 0.0, "the synthetic ground must lie in z = 0");
      ground_min_ = glm::min(ground_min_, glm::vec2(p));
      ground_max_ = glm::max(ground_max_, glm::vec2(p));
    }
  }
  VDTM_CHECK(have_ground);
  face_normals_.reserve(scene.mesh.faces.size());
  for (const auto& f : scene.mesh.faces) {
    const glm::dvec3 a = scene.mesh.vertices[f[0]], b = scene.mesh.vertices[f[1]],
                     c = scene.mesh.vertices[f[2]];
    face_normals_.push_back(glm::vec3(glm::normalize(glm::cross(b - a, c - a))));
  }
  // Afternoon sun from the front-left, 35 degrees up: the front and left façades are lit, the
  // others in shade, and the tree casts a shadow towards the door.
  const float azimuth = glm::radians(-120.0f), elevation = glm::radians(35.0f);
  sun_direction_ = {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                    std::sin(elevation)};
  sun_irradiance_ = {1.25f, 1.18f, 1.08f};
  building_center_ = glm::vec3(0.5 * (scene.building_min + scene.building_max));
}

std::optional<float> SynthShader::GroundHit(const SynthRay& ray) const {
  if (!(ray.direction.z < 0.0f && ray.origin.z > 0.0f)) return std::nullopt;
  const float t = -ray.origin.z / ray.direction.z;
  const glm::vec2 p = glm::vec2(ray.origin) + t * glm::vec2(ray.direction);
  if (p.x < ground_min_.x || p.y < ground_min_.y || p.x > ground_max_.x || p.y > ground_max_.y) {
    return std::nullopt;
  }
  return t;
}

bool SynthShader::Occludes(const SynthRay& ray, float t_max) const {
  const auto ground = GroundHit(ray);
  if (ground && *ground < t_max) return true;
  return bvh_.Occluded(ray, 0.0f, t_max);
}

std::optional<SynthSurface> SynthShader::Trace(const SynthRay& ray) const {
  const auto ground = GroundHit(ray);
  const float t_max = ground ? *ground : std::numeric_limits<float>::max();
  auto hit = bvh_.Intersect(ray, 0.0f, t_max);
  if (!hit && ground) hit = SynthHit{*ground, ground_face_};
  if (!hit) return std::nullopt;
  SynthSurface s;
  s.t = hit->t;
  s.face = hit->face;
  s.point = ray.origin + hit->t * ray.direction;
  s.normal = face_normals_[hit->face];
  if (glm::dot(s.normal, ray.direction) > 0.0f) s.normal = -s.normal;
  s.material = scene_.face_material[hit->face];
  return s;
}

glm::vec3 SynthShader::Sky(const glm::vec3& direction) const {
  const glm::vec3 d = glm::normalize(direction);
  const float up = std::sqrt(std::clamp(d.z, 0.0f, 1.0f));
  return glm::mix(glm::vec3(0.72f, 0.8f, 0.9f), glm::vec3(0.28f, 0.42f, 0.75f), up);
}

glm::vec3 SynthShader::Irradiance(const SynthSurface& surface) const {
  // Sky dome (brighter for up-facing surfaces) plus light bounced off the ground.
  const glm::vec3 ambient = glm::vec3(0.5f, 0.55f, 0.64f) * (0.78f + 0.22f * surface.normal.z);
  const float cos_sun = glm::dot(surface.normal, sun_direction_);
  if (cos_sun <= 0.0f) return ambient;
  const SynthRay shadow{surface.point + kRayOffset * surface.normal, sun_direction_};
  if (Occludes(shadow, std::numeric_limits<float>::max())) return ambient;
  return ambient + cos_sun * sun_irradiance_;
}

bool SynthShader::IsPane(const SynthSurface& surface) const {
  const int32_t index = scene_.face_opening[surface.face];
  if (index < 0) return false;
  const SynthOpening& o = scene_.openings[static_cast<size_t>(index)];
  const glm::vec3 rel = surface.point - glm::vec3(o.origin);
  const float a = glm::dot(rel, glm::vec3(o.u_axis)), b = glm::dot(rel, glm::vec3(o.v_axis));
  const float w = static_cast<float>(o.width), h = static_cast<float>(o.height);
  constexpr float kFrame = 0.07f, kBar = 0.03f;
  if (a < kFrame || a > w - kFrame || b < kFrame || b > h - kFrame) return false;
  if (std::abs(a - 0.5f * w) < kBar) return false;       // mullion
  if (std::abs(b - 0.68f * h) < kBar) return false;      // transom
  return true;
}

glm::vec3 SynthShader::Albedo(const SynthSurface& surface) const {
  const glm::vec3& p = surface.point;
  const glm::vec3& n = surface.normal;
  switch (surface.material) {
    case SynthMaterial::kGround: return GroundAlbedo(p, building_center_);
    case SynthMaterial::kBrick: return BrickAlbedo(p, n);
    case SynthMaterial::kStone: return StoneAlbedo(p, n);
    case SynthMaterial::kAnnexStone: return AnnexAlbedo(p, n);
    case SynthMaterial::kRoof:
      return glm::vec3(0.3f, 0.29f, 0.28f) * Stain(p, 1.5f, 61);
    case SynthMaterial::kGlass:
      if (IsPane(surface)) return glm::vec3(0.02f, 0.025f, 0.03f);
      return glm::vec3(0.85f, 0.85f, 0.8f) * (0.9f + 0.1f * ValueNoise(p * 6.0f, 63));
    case SynthMaterial::kDoor: {
      const int32_t index = scene_.face_opening[surface.face];
      const SynthOpening& o = scene_.openings[static_cast<size_t>(std::max(index, 0))];
      const float a = glm::dot(p - glm::vec3(o.origin), glm::vec3(o.u_axis));
      const int plank = static_cast<int>(std::floor(a / 0.15f));
      const float grain = ValueNoise(glm::vec3(a * 6.0f, p.z * 0.8f, 0.0f), 65);
      return glm::vec3(0.34f, 0.18f, 0.08f) * (0.75f + 0.4f * CellRandom(plank, 0, 67)) *
             (0.8f + 0.35f * grain);
    }
    case SynthMaterial::kTrunk:
      return glm::vec3(0.28f, 0.2f, 0.13f) *
             (0.65f + 0.6f * ValueNoise(p * glm::vec3(8.0f, 8.0f, 1.5f), 71));
    case SynthMaterial::kFoliage:
      return glm::vec3(0.15f, 0.3f, 0.09f) * (0.6f + 0.7f * Fbm(p * 2.5f, 2, 73)) *
             (0.85f + 0.3f * Lattice(static_cast<int>(surface.face), 0, 0, 75));
  }
  return glm::vec3(0.5f);
}

glm::vec3 SynthShader::DiffuseRadiance(const SynthSurface& surface) const {
  return Albedo(surface) * Irradiance(surface);
}

glm::vec3 SynthShader::Shade(const SynthRay& ray, const SynthSurface& surface, int depth) const {
  const glm::vec3 diffuse = DiffuseRadiance(surface);
  if (surface.material != SynthMaterial::kGlass || !IsPane(surface)) return diffuse;
  // Glossy pane: Schlick's Fresnel on a coated glass (F0 = 0.2), a mirror reflection traced once,
  // and a normalised Phong lobe around the sun. Both move with the viewpoint.
  const glm::vec3 d = glm::normalize(ray.direction);
  const float cos_i = std::clamp(-glm::dot(d, surface.normal), 0.0f, 1.0f);
  const float fresnel = 0.2f + 0.8f * std::pow(1.0f - cos_i, 5.0f);
  const glm::vec3 r = d - 2.0f * glm::dot(d, surface.normal) * surface.normal;
  const SynthRay bounce{surface.point + kRayOffset * surface.normal, r};
  const auto next = depth < 1 ? Trace(bounce) : std::nullopt;
  glm::vec3 reflected = next ? Shade(bounce, *next, depth + 1) : Sky(r);
  const float cos_sun = glm::dot(r, sun_direction_);
  if (cos_sun > 0.0f) {
    const SynthRay shadow{bounce.origin, sun_direction_};
    if (!Occludes(shadow, std::numeric_limits<float>::max())) {
      constexpr float kShininess = 64.0f;
      reflected += sun_irradiance_ * ((kShininess + 2.0f) / 6.2831853f) *
                   std::pow(cos_sun, kShininess);
    }
  }
  return (1.0f - fresnel) * diffuse + fresnel * reflected;
}

glm::vec3 SynthShader::Radiance(const SynthRay& ray, std::optional<SynthSurface>* first) const {
  const auto surface = Trace(ray);
  if (first != nullptr) *first = surface;
  if (!surface) return Sky(ray.direction);
  return Shade(ray, *surface, 0);
}

}  // namespace vdtm
