// The background where the proxy is absent (sky, distant scenery): the photographs projected onto
// an environment at infinity and blended view-dependently like the surface.
//
// The environment is a sphere around the proxy, kEnvironmentRadius times its bounding radius (and
// at least twice the viewer's distance, so the viewer is always inside): far enough that sky and
// distant scenery barely move, near enough that the ground beyond the proxy keeps its parallax
// (at infinity, every photo sees the proxy's ground in the directions below the horizon). A
// view's ray meets the sphere at a point X; a photo serves X when X falls inside its frame where
// its own view of the proxy is empty (its depth map has no face there: otherwise the proxy hides
// the environment in that photo), with the feather of that sample; behind a hole (proxy no photo
// saw, too deep to fill: hole_fill.h) the proxy hides X from them all, and the photos' view
// towards X serves instead. Its fitness is the angle
// between its ray to X and the view's, D = 1 - cos; the k+1 are counted by slot share and
// weighted by ULR's falloff as on the surface (fitness.h), so the background is continuous
// across photo edges too. Gaps that no photo saw fill smoothly from their surroundings.
#pragma once

#include <vector>

#include "core/image.h"
#include "render/compositor.h"
#include "render/render_options.h"
#include "render/view_geometry.h"

namespace vdtm {

inline constexpr float kEnvironmentRadius = 8.0f;
// Gaps in the environment no photo saw are filled from around them (pull_push.h) when no deeper
// than this fraction of the frame diagonal.
inline constexpr double kEnvironmentFillLimit = 0.15;

// Fills `out` (RGBA, the view's size: linear RGB premultiplied by alpha, alpha 1 where a photo
// saw the direction, 0 where none did) at every pixel whose state is kEmpty or kHole (no
// surface colour), from `candidates` (their colour levels from first_level resident).
// `mesh_radius`: the proxy's bounding radius about the local origin.
void RenderEnvironment(const std::vector<Candidate>& candidates, const ViewCamera& view,
                       float mesh_radius, const RenderOptions& options,
                       const std::vector<PixelState>& state, FloatImage* out);

// What lies behind the proxy in an output image.
struct Background {
  enum class Kind { kTransparent, kBlack, kColour, kEnvironment };
  Kind kind = Kind::kTransparent;
  glm::vec3 colour{0.0f};  // kColour, linear RGB
};
// "environment", "black", "transparent" or "#RRGGBB" (sRGB hex); false with a reason otherwise.
bool ParseBackground(const std::string& text, Background* out, std::string* why);

// The frame over its background: RGB (3 channels) for every kind but kTransparent, which keeps
// the straight-alpha RGBA as it is. `environment` (kEnvironment: RenderResult::environment at
// the frame's size) may be empty, then black.
FloatImage OverBackground(const FloatImage& rgba, const Background& background,
                          const FloatImage& environment);

}  // namespace vdtm
