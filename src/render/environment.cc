#include "render/environment.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <tbb/parallel_for.h>

#include "core/error.h"
#include "render/fitness.h"
#include "render/hole_fill.h"
#include "render/pull_push.h"

namespace vdtm {
namespace {

// A photo that sees one direction's point on the environment sphere: its fitness and where.
struct DirectionPhoto {
  int32_t j;
  float penalty, u, v, z;
};

// A sample in one direction's blend.
struct DirectionSample {
  float penalty, share;
  glm::vec4 texel;
  float presence;  // Candidate::presence
  int32_t source;
  glm::vec3 correction;  // 1 / the photo's exposure gain
};

// The photos that serve `point`, the environment sphere's point in the view's direction `d`,
// into `out`, best first. `hole`: the pixel is a hole of the surface.
inline void PhotosOfPoint(const std::vector<Candidate>& candidates, const glm::vec3& point,
                          const glm::vec3& d, bool hole, std::vector<DirectionPhoto>* out) {
  std::vector<DirectionPhoto>& entries = *out;
  const int n = static_cast<int>(candidates.size());
  entries.clear();
  for (int j = 0; j < n; ++j) {
    const Candidate& c = candidates[j];
    const glm::vec4 h(point, 1.0f);
    const float hz = glm::dot(c.rows[2], h);
    if (!(hz > 0.0f)) continue;
    const float u = glm::dot(c.rows[0], h) / hz;
    const float v = glm::dot(c.rows[1], h) / hz;
    if (!(u >= 0.0f && v >= 0.0f && u <= c.width && v <= c.height)) continue;
    // Seen by the photo only where its view of the proxy is empty: any face there is nearer.
    // Behind a hole (proxy that no photo saw), the proxy hides the sphere from every photo
    // that looks that way; there the photos' view in that direction is the best guess.
    if (!hole) {
      const int dx = std::min(c.depth_w - 1, std::max(0, static_cast<int>(u * c.depth_sx)));
      const int dy = std::min(c.depth_h - 1, std::max(0, static_cast<int>(v * c.depth_sy)));
      if (DepthFaceAt(c, static_cast<size_t>(dy) * c.depth_w + dx) != kNoFace) continue;
    }
    // Fitness: the angle between the photo's ray to the point and the view's.
    const glm::vec3 to_photo = glm::normalize(point - c.center);
    DirectionPhoto e{j, 1.0f - glm::dot(to_photo, d), u, v, hz};
    size_t at = entries.size();
    entries.push_back(e);
    while (at > 0 && entries[at - 1].penalty > e.penalty) {
      entries[at] = entries[at - 1];
      --at;
    }
    entries[at] = e;
  }
}

// The blend of one direction from its photos `entries` (PhotosOfPoint), the point `t` along
// the ray: as many as fill `slots`, weighted by ULR's falloff. `scratch` is reused.
inline PixelBlend BlendDirection(const std::vector<Candidate>& candidates,
                                 const std::vector<DirectionPhoto>& entries, float t,
                                 float virtual_focal, float slots, const RenderOptions& options,
                                 std::vector<DirectionSample>* scratch) {
  std::vector<DirectionSample>& taken = *scratch;
  taken.clear();
  float mass = 0.0f;
  for (const DirectionPhoto& e : entries) {
    const Candidate& c = candidates[e.j];
    const float edge = std::min({e.u, c.width - e.u, e.v, c.height - e.v});
    // Source pixels per output pixel: the photo's and the view's angular resolutions at
    // their distances from the point.
    const float footprint = c.focal / virtual_focal * t / e.z;
    glm::vec4 texel = SampleFiltered(*c.view, c.first_level, e.u, e.v, footprint);
    if (edge < 0.5f) texel *= 2.0f * std::max(edge, 0.0f);
    if (!(texel.w > 0.0f)) continue;
    // A photo fading in or out of the frame's set holds that part of its slot
    // (Candidate::presence, as on the surface).
    taken.push_back({e.penalty, SlotShare(texel.w) * c.presence, texel, c.presence, c.source, c.correction});
    mass += taken.back().share;
    if (mass >= slots) break;
  }
  PixelBlend blend;
  if (taken.empty()) return blend;
  const float before = taken.size() >= 2 ? taken[taken.size() - 2].penalty : 0.0f;
  const float thresh = UlrThreshold(
      taken[0].penalty, SlotThreshold(before, taken.back().penalty, taken.back().share, mass, slots));
  for (const DirectionSample& t : taken) {
    const float weight = t.texel.w * t.presence * UlrWeight(t.penalty, thresh, options.epsilon);
    if (weight > 0.0f) blend.Add(t.texel, weight, t.source, t.correction);
  }
  return blend;
}

// The gaps of `out` (RenderEnvironment's, `state` the surface's) that are small, filled.
void FillEnvironmentGaps(const std::vector<PixelState>& state, int width, int height,
                         FloatImage* out) {
  // Directions no photo saw but next to ones they did (the sky behind a roofline, which every
  // photo sees the building in front of; seams between photos' frames): the sky and far scenery
  // are smooth, so gaps fill smoothly from around them (pull-push: growing them ring by ring
  // drew streaks across the sky), up to kEnvironmentFillLimit of the diagonal; wider ones stay
  // empty. Only the environment's own pixels fill: the surface's are none of its business.
  PullPushFill(out, FillDepthLimit(width, height, kEnvironmentFillLimit));
  for (size_t i = 0; i < state.size(); ++i) {
    if (state[i] != PixelState::kEmpty && state[i] != PixelState::kHole) {
      for (int c = 0; c < 4; ++c) out->data[4 * i + c] = 0.0f;
    }
  }
}

}  // namespace

void RenderEnvironment(const std::vector<Candidate>& candidates, const ViewCamera& view,
                       float mesh_radius, const RenderOptions& options,
                       const std::vector<PixelState>& state, FloatImage* out) {
  const PinholeIntrinsics& k = view.intrinsics;
  out->width = k.width;
  out->height = k.height;
  out->channels = 4;
  out->data.assign(static_cast<size_t>(k.width) * k.height * 4, 0.0f);
  const int n = static_cast<int>(candidates.size());
  if (n == 0) return;
  // The environment sphere: centred on the proxy (the local frame's origin), well beyond it and
  // beyond the viewer, so sky and far ground keep a little parallax instead of none.
  const float radius = std::max(kEnvironmentRadius * mesh_radius, 2.0f * glm::length(view.center));
  const float virtual_focal = static_cast<float>(std::sqrt(k.fx * k.fy));
  const glm::mat3 local_from_cam = glm::transpose(view.rotation);
  const float slots = static_cast<float>(std::max(1, options.k) + 1);
  tbb::parallel_for(0, k.height, [&](int y) {
    std::vector<DirectionPhoto> entries;
    entries.reserve(n);
    std::vector<DirectionSample> taken;
    taken.reserve(n);
    for (int x = 0; x < k.width; ++x) {
      const size_t i = static_cast<size_t>(y) * k.width + x;
      if (state[i] != PixelState::kEmpty && state[i] != PixelState::kHole) continue;
      const bool hole = state[i] == PixelState::kHole;
      const glm::vec3 ray_cam((x + 0.5 - k.cx) / k.fx, (y + 0.5 - k.cy) / k.fy, 1.0);
      const glm::vec3 d = glm::normalize(local_from_cam * ray_cam);
      // The ray leaves the sphere (the viewer is inside it) at t: |o + t d| = radius.
      const float b = glm::dot(view.center, d);
      const float t = -b + std::sqrt(std::max(0.0f, b * b - glm::dot(view.center, view.center) + radius * radius));
      const glm::vec3 point = view.center + t * d;
      PhotosOfPoint(candidates, point, d, hole, &entries);
      const PixelBlend blend =
          BlendDirection(candidates, entries, t, virtual_focal, slots, options, &taken);
      if (!(blend.total > 0.0f)) continue;
      const glm::vec3 colour = blend.sum / blend.total;
      float* rgba = &out->data[4 * i];
      rgba[0] = colour.r;
      rgba[1] = colour.g;
      rgba[2] = colour.b;
      rgba[3] = 1.0f;
    }
  });
  FillEnvironmentGaps(state, k.width, k.height, out);
}

bool ParseBackground(const std::string& text, Background* out, std::string* why) {
  Background b;
  if (text == "environment") {
    b.kind = Background::Kind::kEnvironment;
  } else if (text == "black") {
    b.kind = Background::Kind::kBlack;
  } else if (text == "transparent") {
    b.kind = Background::Kind::kTransparent;
  } else {
    unsigned r = 0, g = 0, bl = 0;
    char tail = 0;
    if (text.size() != 7 || std::sscanf(text.c_str(), "#%2x%2x%2x%c", &r, &g, &bl, &tail) != 3) {
      *why = "expected environment, black, transparent or #RRGGBB, got '" + text + "'";
      return false;
    }
    b.kind = Background::Kind::kColour;
    b.colour = glm::vec3(SrgbToLinear(r / 255.0f), SrgbToLinear(g / 255.0f), SrgbToLinear(bl / 255.0f));
  }
  *out = b;
  return true;
}

FloatImage OverBackground(const FloatImage& rgba, const Background& background,
                          const FloatImage& environment) {
  VDTM_CHECK(rgba.channels == 4);
  if (background.kind == Background::Kind::kTransparent) return rgba;
  const bool env = background.kind == Background::Kind::kEnvironment && !environment.data.empty();
  if (env) VDTM_CHECK(environment.width == rgba.width && environment.height == rgba.height && environment.channels == 4);
  FloatImage rgb(rgba.width, rgba.height, 3);
  const size_t pixels = static_cast<size_t>(rgba.width) * rgba.height;
  for (size_t i = 0; i < pixels; ++i) {
    const float* c = &rgba.data[4 * i];
    glm::vec3 behind = background.kind == Background::Kind::kColour ? background.colour : glm::vec3(0.0f);
    if (env) {
      const float* e = &environment.data[4 * i];
      behind = glm::vec3(e[0], e[1], e[2]);  // premultiplied
    }
    for (int ch = 0; ch < 3; ++ch) rgb.data[3 * i + ch] = c[ch] * c[3] + behind[ch] * (1.0f - c[3]);
  }
  return rgb;
}

}  // namespace vdtm
