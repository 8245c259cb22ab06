#include "render/compositor.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "render/fitness.h"

namespace vdtm {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// tan(incidence) is clamped: beyond ~87 degrees the bias would swallow any occluder.
constexpr float kMaxTanIncidence = 20.0f;

// What the candidate loop leaves for one candidate at one pixel.
struct Probe {
  float penalty;  // +inf: outside the frame, behind the camera or seeing the other side
  float u, v, z;
  float tan_incidence;
};

struct Sample {
  int32_t candidate;
  float penalty;
  float u, v;
};

}  // namespace

Candidate MakeCandidate(const SourceView& view, int32_t source, const RenderOptions& options) {
  Candidate c;
  c.view = &view;
  c.source = source;
  for (int i = 0; i < 3; ++i) c.rows[i] = view.camera.projection_rows[i];
  c.center = view.camera.center;
  c.width = static_cast<float>(view.width());
  c.height = static_cast<float>(view.height());
  const PinholeIntrinsics& dk = view.depth_camera.intrinsics;
  c.depth_w = dk.width;
  c.depth_h = dk.height;
  c.depth_sx = static_cast<float>(dk.width) / view.width();
  c.depth_sy = static_cast<float>(dk.height) / view.height();
  c.bias_per_depth = static_cast<float>(options.depth_bias_pixels / std::min(dk.fx, dk.fy));
  return c;
}

bool VisibleIn(const Candidate& c, float u, float v, float z, int32_t face, float tan_incidence) {
  const int x = std::min(c.depth_w - 1, std::max(0, static_cast<int>(u * c.depth_sx)));
  const int y = std::min(c.depth_h - 1, std::max(0, static_cast<int>(v * c.depth_sy)));
  const size_t i = static_cast<size_t>(y) * c.depth_w + x;
  if (c.view->depth_face[i] == face) return true;
  const float tolerance =
      z * c.bias_per_depth * (1.0f + std::min(tan_incidence, kMaxTanIncidence));
  return std::abs(c.view->depth[i] - z) <= tolerance;
}

void Composite(const std::vector<Candidate>& candidates, const GBuffer& g,
               const glm::vec3& virtual_center, const RenderOptions& options,
               const std::vector<int32_t>& face_rank, RenderResult* out) {
  const int w = g.width, h = g.height;
  const size_t pixels = static_cast<size_t>(w) * h;
  out->color = FloatImage(w, h, 4, 0.0f);
  out->state.assign(pixels, PixelState::kEmpty);
  out->total_weight.assign(pixels, 0.0f);
  out->top_source.assign(pixels, -1);
  out->contributors.assign(pixels, 0);
  const int n = static_cast<int>(candidates.size());
  const int k = std::max(1, options.k);
  const BlendMode mode = options.blend;

  tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const tbb::blocked_range<int>& rows) {
    std::vector<Probe> probes(n);
    std::vector<Sample> chosen;
    chosen.reserve(n);
    for (int y = rows.begin(); y != rows.end(); ++y) {
      for (int x = 0; x < w; ++x) {
        const size_t i = g.Index(x, y);
        const int32_t face = g.face_id[i];
        if (face == kNoFace) continue;
        const glm::vec3 p = g.position[i];
        const glm::vec3 normal = g.normal[i];
        const glm::vec3 virtual_ray = glm::normalize(p - virtual_center);
        const float n_dot_v = glm::dot(normal, virtual_ray);

        // 1. Project into every candidate; reject cheaply (frame, side); score fitness. The
        // per-face baseline ranks by its view-independent face order instead.
        const int32_t* rank_row =
            mode == BlendMode::kBestPerFace ? &face_rank[static_cast<size_t>(face) * n] : nullptr;
        for (int j = 0; j < n; ++j) {
          Probe& pr = probes[j];
          pr.penalty = kInf;
          const Candidate& c = candidates[j];
          const float hz = glm::dot(glm::vec3(c.rows[2]), p) + c.rows[2].w;
          if (!(hz > 0.0f)) continue;
          const float hx = glm::dot(glm::vec3(c.rows[0]), p) + c.rows[0].w;
          const float hy = glm::dot(glm::vec3(c.rows[1]), p) + c.rows[1].w;
          if (hx < 0.0f || hy < 0.0f || hx > c.width * hz || hy > c.height * hz) continue;
          const glm::vec3 d = p - c.center;
          const float n_dot_d = glm::dot(normal, d);
          if (!(n_dot_d * n_dot_v > 0.0f)) continue;  // the photo sees the other side
          pr.penalty = rank_row != nullptr
                           ? static_cast<float>(rank_row[j])
                           : FitnessPenalty(options.fitness, d, virtual_ray, normal);
          const float inv_z = 1.0f / hz;
          pr.u = hx * inv_z;
          pr.v = hy * inv_z;
          pr.z = hz;
          const float d2 = glm::dot(d, d);
          pr.tan_incidence = std::sqrt(std::max(0.0f, d2 - n_dot_d * n_dot_d)) / std::abs(n_dot_d);
        }

        // 2. Walk candidates by increasing penalty; keep the first k+1 visible ones (the k to
        // blend and the threshold of ULR's falloff). Ties go to the lower index.
        chosen.clear();
        const int wanted = mode == BlendMode::kViewDependent ? k + 1
                           : mode == BlendMode::kAverage     ? n
                                                             : 1;
        while (static_cast<int>(chosen.size()) < wanted) {
          int best = -1;
          float best_penalty = kInf;
          for (int j = 0; j < n; ++j) {
            if (probes[j].penalty < best_penalty) {
              best_penalty = probes[j].penalty;
              best = j;
            }
          }
          if (best < 0) break;
          Probe& pr = probes[best];
          if (VisibleIn(candidates[best], pr.u, pr.v, pr.z, face, pr.tan_incidence)) {
            chosen.push_back({best, pr.penalty, pr.u, pr.v});
          }
          pr.penalty = kInf;
        }

        // 3. Weights: ULR falloff x feather (or the baselines' flat weights); normalise.
        int blend_count = static_cast<int>(chosen.size());
        float thresh = kInf;
        if (mode == BlendMode::kViewDependent && blend_count == k + 1) {
          thresh = chosen[k].penalty;
          blend_count = k;
        }
        glm::vec3 sum(0.0f);
        float total = 0.0f, top_weight = 0.0f;
        int32_t top = -1;
        uint8_t count = 0;
        for (int s = 0; s < blend_count; ++s) {
          const Sample& sample = chosen[s];
          const Candidate& c = candidates[sample.candidate];
          const glm::vec4 texel = SampleBilinear(*c.view, sample.u, sample.v);
          const float feather = texel.w;
          if (!(feather > 0.0f)) continue;
          float weight = feather;
          if (mode == BlendMode::kViewDependent) {
            weight *= UlrWeight(sample.penalty, thresh, options.epsilon);
          } else if (mode == BlendMode::kAverage) {
            weight = 1.0f;
          }
          if (!(weight > 0.0f)) continue;
          // The texel is premultiplied by its feather: divide it out for the colour.
          sum += (weight / feather) * glm::vec3(texel);
          total += weight;
          if (count < 255) ++count;
          if (weight > top_weight) {
            top_weight = weight;
            top = c.source;
          }
        }
        float* rgba = out->color.pixel(x, y);
        if (total > 0.0f) {
          const glm::vec3 colour = sum / total;
          rgba[0] = colour.r;
          rgba[1] = colour.g;
          rgba[2] = colour.b;
          rgba[3] = 1.0f;
          out->state[i] = PixelState::kColoured;
        } else {
          out->state[i] = PixelState::kHole;
        }
        out->total_weight[i] = total;
        out->top_source[i] = top;
        out->contributors[i] = count;
      }
    }
  });
}

}  // namespace vdtm
