#include "render/candidate.h"

#include <string>

#include "core/error.h"

namespace vdtm {

Frustum FrustumOf(const Candidate& c) {
  Frustum f;
  f.planes[0] = c.rows[0];
  f.planes[1] = c.rows[1];
  f.planes[2] = c.width * c.rows[2] - c.rows[0];
  f.planes[3] = c.height * c.rows[2] - c.rows[1];
  f.planes[4] = c.rows[2];
  return f;
}

bool BoxMayBeInside(const Frustum& f, const glm::vec3& lo, const glm::vec3& hi) {
  for (const glm::vec4& plane : f.planes) {
    float best = plane.w;
    for (int a = 0; a < 3; ++a) best += plane[a] * (plane[a] > 0.0f ? hi[a] : lo[a]);
    if (best < 0.0f) return false;
  }
  return true;
}

namespace {

void SetDepthLevel(const SourceView& view, int level, const RenderOptions& options, Candidate* c) {
  const DepthLevel& d = view.depth[level];
  VDTM_CHECK_MSG(d.resident(), "depth level " + std::to_string(level) + " of " + view.name +
                                   " is not resident");
  VDTM_CHECK(view.face_planes != nullptr);
  c->depth_face16 = d.data16();
  c->depth_face32 = d.data32();
  c->face_planes = view.face_planes->data();
  c->depth_w = d.width;
  c->depth_h = d.height;
  c->depth_sx = static_cast<float>(d.width) / view.width();
  c->depth_sy = static_cast<float>(d.height) / view.height();
  const PinholeIntrinsics& k = view.camera.intrinsics;
  const double focal = std::min(k.fx * d.width / k.width, k.fy * d.height / k.height);
  c->bias_per_depth = static_cast<float>(options.depth_bias_pixels / focal);
}

}  // namespace

Candidate MakeCoarseCandidate(const SourceView& view, int32_t source, const RenderOptions& options) {
  Candidate c;
  c.view = &view;
  c.source = source;
  for (int i = 0; i < 3; ++i) c.rows[i] = view.camera.projection_rows[i];
  c.center = view.camera.center;
  c.width = static_cast<float>(view.width());
  c.height = static_cast<float>(view.height());
  c.focal = static_cast<float>(std::sqrt(view.camera.intrinsics.fx * view.camera.intrinsics.fy));
  c.first_level = view.color_levels();  // samples nothing
  SetDepthLevel(view, view.depth_levels() - 1, options, &c);
  return c;
}

Candidate MakeCandidate(const SourceView& view, int32_t source, const RenderOptions& options,
                        int first_level) {
  VDTM_CHECK(first_level >= 0 && first_level < view.color_levels());
  VDTM_CHECK_MSG(first_level >= view.first_resident,
                 "colour level " + std::to_string(first_level) + " of " + view.name +
                     " is not resident");
  Candidate c = MakeCoarseCandidate(view, source, options);
  c.first_level = first_level;
  SetDepthLevel(view, view.DepthLevelFor(first_level), options, &c);
  return c;
}

Candidate WithCoarsestDepth(const Candidate& c, const RenderOptions& options) {
  Candidate coarse = c;
  SetDepthLevel(*c.view, c.view->depth_levels() - 1, options, &coarse);
  return coarse;
}

}  // namespace vdtm
