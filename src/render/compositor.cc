#include "render/compositor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "render/fitness.h"
#include "render/vertex_weights.h"

namespace vdtm {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr int kTile = 16;

// A candidate that passed the frame and side tests at one pixel, as one sortable key: its
// penalty's bits above its slot in the tile's arrays (TileCandidates), where its projection
// waits until the walk reaches it. Penalties are >= +0 (PenaltyBits), whose bits order as the
// floats do, so keys order by penalty with ties by slot: one integer comparison.
using Probe = uint64_t;
inline uint32_t PenaltyBits(float penalty) {
  uint32_t bits;
  const float canonical = penalty + 0.0f;  // -0 -> +0, which compares equal to it
  std::memcpy(&bits, &canonical, sizeof(bits));
  return bits;
}
inline Probe MakeProbe(float penalty, int32_t q) {
  return static_cast<uint64_t>(PenaltyBits(penalty)) << 32 | static_cast<uint32_t>(q);
}
inline int32_t SlotOf(Probe p) { return static_cast<int32_t>(p & 0xFFFFFFFFu); }
inline float PenaltyOf(Probe p) {
  const uint32_t bits = static_cast<uint32_t>(p >> 32);
  float penalty;
  std::memcpy(&penalty, &bits, sizeof(penalty));
  return penalty;
}

// A visible candidate with its sample, in the running selection of one pixel.
struct Sample {
  int32_t candidate;
  float penalty;    // D, or the mode's rank
  glm::vec4 texel;  // premultiplied colour, feather in alpha
  float share;      // of a blend slot: SlotShare(feather)
};



// The kept candidates of one tile as structure-of-arrays, so that the per-pixel projection and
// fitness loop runs branch-free over contiguous floats (vectorised by the compiler).
struct TileCandidates {
  int count = 0;
  std::vector<int32_t> index;
  std::vector<float> r0x, r0y, r0z, r0w, r1x, r1y, r1z, r1w, r2x, r2y, r2z, r2w;
  std::vector<float> cx, cy, cz, width, height;
  // Per pixel results.
  // u, v: the projection in the candidate's pixels (hx / hz, hy / hz), hz its camera depth.
  std::vector<float> u, v, hz, d2, n_dot_d, penalty;

  explicit TileCandidates(int candidates) {
    const int n = (candidates + 3) / 4 * 4;
    for (std::vector<float>* v : {&r0x, &r0y, &r0z, &r0w, &r1x, &r1y, &r1z, &r1w, &r2x, &r2y,
                                  &r2z, &r2w, &cx, &cy, &cz, &width, &height, &u, &v, &hz,
                                  &d2, &n_dot_d, &penalty}) {
      v->resize(n);
    }
    index.resize(n);
  }
  // Pads to a multiple of 4 with entries that fail the frame test (negative width).
  void Pad() {
    for (int q = count; q % 4 != 0; ++q) {
      r0x[q] = r0y[q] = r0z[q] = r1x[q] = r1y[q] = r1z[q] = r2x[q] = r2y[q] = r2z[q] = 0.0f;
      r0w[q] = r1w[q] = 0.0f;
      r2w[q] = 1.0f;
      cx[q] = cy[q] = cz[q] = 0.0f;
      width[q] = height[q] = -1.0f;
      index[q] = -1;
    }
  }
  void Set(int q, int32_t j, const Candidate& c) {
    index[q] = j;
    r0x[q] = c.rows[0].x; r0y[q] = c.rows[0].y; r0z[q] = c.rows[0].z; r0w[q] = c.rows[0].w;
    r1x[q] = c.rows[1].x; r1y[q] = c.rows[1].y; r1z[q] = c.rows[1].z; r1w[q] = c.rows[1].w;
    r2x[q] = c.rows[2].x; r2y[q] = c.rows[2].y; r2z[q] = c.rows[2].z; r2w[q] = c.rows[2].w;
    cx[q] = c.center.x; cy[q] = c.center.y; cz[q] = c.center.z;
    width[q] = c.width;
    height[q] = c.height;
  }
};

// Projects the surface point p (normal n, unit virtual ray vr) into every tile candidate and
// scores the thesis penalty (fitness.h: |d x vr| / |n . d|, continued by 2|d| - |d x vr| past
// 90 degrees); +inf marks candidates outside their frame, behind, or seeing the other side of
// the surface. Four candidates at a time with SSE2 (the arrays are padded to a multiple of 4
// with candidates that always fail), the same IEEE operations as the scalar version.
void ProbeAll(TileCandidates& t, const glm::vec3& p, const glm::vec3& n, const glm::vec3& vr,
              bool thesis) {
  const float n_dot_v = glm::dot(n, vr);
  const int m = t.count;
#if defined(__SSE2__)
  const __m128 px = _mm_set1_ps(p.x), py = _mm_set1_ps(p.y), pz = _mm_set1_ps(p.z);
  const __m128 nx = _mm_set1_ps(n.x), ny = _mm_set1_ps(n.y), nz = _mm_set1_ps(n.z);
  const __m128 vx = _mm_set1_ps(vr.x), vy = _mm_set1_ps(vr.y), vz = _mm_set1_ps(vr.z);
  const __m128 ndv = _mm_set1_ps(n_dot_v), zero = _mm_setzero_ps(), two = _mm_set1_ps(2.0f);
  const __m128 inf = _mm_set1_ps(kInf), sign = _mm_set1_ps(-0.0f);
  const __m128 use_penalty = _mm_castsi128_ps(_mm_set1_epi32(thesis ? -1 : 0));
  for (int q = 0; q < m; q += 4) {
    const auto dot4 = [&](const std::vector<float>& a, const std::vector<float>& b,
                          const std::vector<float>& c, const std::vector<float>& w) {
      return _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_loadu_ps(&a[q]), px),
                                              _mm_mul_ps(_mm_loadu_ps(&b[q]), py)),
                                   _mm_mul_ps(_mm_loadu_ps(&c[q]), pz)),
                        _mm_loadu_ps(&w[q]));
    };
    const __m128 hx = dot4(t.r0x, t.r0y, t.r0z, t.r0w);
    const __m128 hy = dot4(t.r1x, t.r1y, t.r1z, t.r1w);
    const __m128 hz = dot4(t.r2x, t.r2y, t.r2z, t.r2w);
    const __m128 dx = _mm_sub_ps(px, _mm_loadu_ps(&t.cx[q]));
    const __m128 dy = _mm_sub_ps(py, _mm_loadu_ps(&t.cy[q]));
    const __m128 dz = _mm_sub_ps(pz, _mm_loadu_ps(&t.cz[q]));
    const __m128 nd = _mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, dx), _mm_mul_ps(ny, dy)), _mm_mul_ps(nz, dz));
    const __m128 crx = _mm_sub_ps(_mm_mul_ps(dy, vz), _mm_mul_ps(dz, vy));
    const __m128 cry = _mm_sub_ps(_mm_mul_ps(dz, vx), _mm_mul_ps(dx, vz));
    const __m128 crz = _mm_sub_ps(_mm_mul_ps(dx, vy), _mm_mul_ps(dy, vx));
    const __m128 sin_len = _mm_sqrt_ps(
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(crx, crx), _mm_mul_ps(cry, cry)), _mm_mul_ps(crz, crz)));
    const __m128 cos_len = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, vx), _mm_mul_ps(dy, vy)), _mm_mul_ps(dz, vz));
    const __m128 d2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
    const __m128 forward_mask = _mm_cmpge_ps(cos_len, zero);
    __m128 numerator = sin_len;
    if (_mm_movemask_ps(forward_mask) != 0xF) {  // rays more than 90 degrees apart: 2|d| - sin
      const __m128 backward = _mm_sub_ps(_mm_mul_ps(two, _mm_sqrt_ps(d2)), sin_len);
      numerator =
          _mm_or_ps(_mm_and_ps(forward_mask, sin_len), _mm_andnot_ps(forward_mask, backward));
    }
    const __m128 penalty = _mm_div_ps(numerator, _mm_andnot_ps(sign, nd));
    __m128 ok = _mm_cmpgt_ps(hz, zero);
    ok = _mm_and_ps(ok, _mm_cmpge_ps(hx, zero));
    ok = _mm_and_ps(ok, _mm_cmpge_ps(hy, zero));
    ok = _mm_and_ps(ok, _mm_cmple_ps(hx, _mm_mul_ps(_mm_loadu_ps(&t.width[q]), hz)));
    ok = _mm_and_ps(ok, _mm_cmple_ps(hy, _mm_mul_ps(_mm_loadu_ps(&t.height[q]), hz)));
    ok = _mm_and_ps(ok, _mm_cmpgt_ps(_mm_mul_ps(nd, ndv), zero));
    const __m128 score = _mm_or_ps(_mm_and_ps(use_penalty, penalty), _mm_andnot_ps(use_penalty, zero));
    // The projection divided out here, four at a time, off the way from a walked sample to its
    // taps; the same operations as the scalar 1 / z and products.
    const __m128 inv_z = _mm_div_ps(_mm_set1_ps(1.0f), hz);
    _mm_storeu_ps(&t.u[q], _mm_mul_ps(hx, inv_z));
    _mm_storeu_ps(&t.v[q], _mm_mul_ps(hy, inv_z));
    _mm_storeu_ps(&t.hz[q], hz);
    _mm_storeu_ps(&t.d2[q], d2);
    _mm_storeu_ps(&t.n_dot_d[q], nd);
    _mm_storeu_ps(&t.penalty[q], _mm_or_ps(_mm_and_ps(ok, score), _mm_andnot_ps(ok, inf)));
  }
#else
  for (int q = 0; q < m; ++q) {
    const float hx = t.r0x[q] * p.x + t.r0y[q] * p.y + t.r0z[q] * p.z + t.r0w[q];
    const float hy = t.r1x[q] * p.x + t.r1y[q] * p.y + t.r1z[q] * p.z + t.r1w[q];
    const float hz = t.r2x[q] * p.x + t.r2y[q] * p.y + t.r2z[q] * p.z + t.r2w[q];
    const glm::vec3 d(p.x - t.cx[q], p.y - t.cy[q], p.z - t.cz[q]);
    const float nd = glm::dot(n, d);
    const bool ok = hz > 0.0f && hx >= 0.0f && hy >= 0.0f && hx <= t.width[q] * hz &&
                    hy <= t.height[q] * hz && nd * n_dot_v > 0.0f;
    const float inv_z = 1.0f / hz;
    t.u[q] = hx * inv_z;
    t.v[q] = hy * inv_z;
    t.hz[q] = hz;
    t.d2[q] = glm::dot(d, d);
    t.n_dot_d[q] = nd;
    t.penalty[q] = ok ? (thesis ? FitnessPenalty(FitnessMetric::kThesis, d, vr, n) : 0.0f) : kInf;
  }
#endif
}

// One pixel's blend into `out`'s colour, state and layers (a hole where it has no weight).
inline void WritePixel(size_t i, const PixelBlend& blend, RenderResult* out) {
  float* rgba = &out->color.data[4 * i];
  if (blend.total > 0.0f) {
    const glm::vec3 colour = blend.sum / blend.total;
    rgba[0] = colour.r;
    rgba[1] = colour.g;
    rgba[2] = colour.b;
    rgba[3] = 1.0f;
    out->state[i] = PixelState::kColoured;
  } else {
    out->state[i] = PixelState::kHole;
  }
  out->total_weight[i] = blend.total;
  out->top_source[i] = blend.top;
  out->contributors[i] = blend.count;
}

// Which side of each face each candidate sees, against the virtual camera's side: a planar
// face is seen from one side by all its pixels, so this per-pixel test is per face.
// Faces x candidates, 1 where the candidate sees the virtual camera's side.
std::vector<uint8_t> SameSides(const std::vector<Candidate>& candidates, const LocalMesh& mesh,
                               const glm::vec3& virtual_center) {
  const int n = static_cast<int>(candidates.size());
  const int faces = static_cast<int>(mesh.faces.size());
  std::vector<uint8_t> same_side(static_cast<size_t>(faces) * n, 0);
  for (int f = 0; f < faces; ++f) {
    const glm::vec3 normal = mesh.face_normals[f];
    const float offset = glm::dot(normal, mesh.vertices[mesh.faces[f][0]]);
    const float side_v = glm::dot(normal, virtual_center) - offset;
    for (int j = 0; j < n; ++j) {
      const float side_r = glm::dot(normal, candidates[j].center) - offset;
      same_side[static_cast<size_t>(f) * n + j] = side_v * side_r > 0.0f;
    }
  }
  return same_side;
}

// What every tile of one frame's blend reads: Composite's inputs and its per-frame tables, by
// reference, so that each task holds a copy (one load less per use in the per-pixel loop).
struct CompositeFrame {
  const std::vector<Candidate>& candidates;
  const LocalMesh& mesh;
  const GBuffer& g;
  const glm::vec3& virtual_center;
  const RenderOptions& options;
  const std::vector<int32_t>& face_rank;
  const InterpolatedWeights* interpolated;
  const std::vector<Frustum>& frusta;     // per candidate
  const std::vector<uint8_t>& same_side;  // SameSides
  int n, k;
  BlendMode mode;
  float inv_focal;
};

// One task's scratch, reused by its tiles and their pixels.
struct TileScratch {
  explicit TileScratch(int n) : probes(n), order(n), tile(n), chosen(n) {}
  std::vector<Probe> probes;  // one pixel's, by penalty
  // The tile's slots in the order of the previous pixel's penalties: neighbouring pixels rank
  // the photos alike, so the next pixel's sort starts almost sorted.
  std::vector<int32_t> order;
  TileCandidates tile;
  std::vector<int32_t> tile_faces;
  std::vector<Sample> chosen;  // one pixel's running selection: its first `chosen_count`
  int chosen_count = 0;
};

// The tile [x0, x1) x [y0, y1) into `s->tile`: false when it shows no surface.
inline bool CullTile(const CompositeFrame& frame, int x0, int y0, int x1, int y1, TileScratch* s) {
  const GBuffer& g = frame.g;
  const int n = frame.n;
  TileCandidates& tile = s->tile;
  std::vector<int32_t>& tile_faces = s->tile_faces;
  // The tile's surface: bounding box and faces; then the candidates that may see any
  // of it (exact culls only: frame and side).
  glm::vec3 lo(kInf), hi(-kInf);
  tile_faces.clear();
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const size_t i = g.Index(x, y);
      const int32_t f = g.face_id[i];
      if (f == kNoFace) continue;
      lo = glm::min(lo, g.position[i]);
      hi = glm::max(hi, g.position[i]);
      if (std::find(tile_faces.begin(), tile_faces.end(), f) == tile_faces.end()) {
        tile_faces.push_back(f);
      }
    }
  }
  if (tile_faces.empty()) return false;
  tile.count = 0;
  for (int j = 0; j < n; ++j) {
    bool any_side = false;
    for (int32_t f : tile_faces) any_side |= frame.same_side[static_cast<size_t>(f) * n + j] != 0;
    if (any_side && BoxMayBeInside(frame.frusta[j], lo, hi)) tile.Set(tile.count++, j, frame.candidates[j]);
  }
  tile.Pad();
  for (int q = 0; q < tile.count; ++q) s->order[q] = q;
  return true;
}

// One covered pixel's surface point, as the steps of its blend read it.
struct SurfacePixel {
  int32_t face;
  glm::vec3 p, normal, virtual_ray;
  float cos_v;
  float pixel_footprint;  // z_v / f_v
  float cos_ratio_bound;  // SampleForFootprint's
};

// Step 1 of a pixel's blend: its candidates that pass into `s->probes`, by penalty; returns
// how many. `rank_row`: the face's ranks (kBestPerFace), else null.
inline int ProbeCandidates(const CompositeFrame& frame, const SurfacePixel& px,
                           const int32_t* rank_row, TileScratch* s) {
  const RenderOptions& options = frame.options;
  TileCandidates& tile = s->tile;
  // 1. Project into every kept candidate; reject cheaply (side, frame); score.
  // Survivors go into a dense list, sorted by penalty (insertion: a handful).
  ProbeAll(tile, px.p, px.normal, px.virtual_ray, options.fitness == FitnessMetric::kThesis);
  // Every slot gets a key, the failed ones with penalty +inf: their keys sort after all others
  // (by slot), so the sort needs no branch on failure and leaves the failed ones last.
  const int m = tile.count;
  Probe* probes = s->probes.data();
  int32_t* order = s->order.data();
  const bool plain = rank_row == nullptr && options.fitness == FitnessMetric::kThesis;
  for (int o = 0; o < m; ++o) {
    const int q = order[o];
    float penalty = tile.penalty[q];
    if (!plain && penalty != kInf) {
      if (rank_row != nullptr) {
        penalty = static_cast<float>(rank_row[tile.index[q]]);
      } else {
        const glm::vec3 d = px.p - frame.candidates[tile.index[q]].center;
        penalty = FitnessPenalty(options.fitness, d, px.virtual_ray, px.normal);
      }
    }
    // By penalty, ties in slot order (slots follow the candidates' order): one order whatever
    // the order the slots come in, so deterministic.
    const Probe pr = MakeProbe(penalty, q);
    int at = o;
    while (at > 0 && probes[at - 1] > pr) {
      probes[at] = probes[at - 1];
      --at;
    }
    probes[at] = pr;
  }
  int valid = m;
  while (valid > 0 && !(PenaltyOf(probes[valid - 1]) < kInf)) --valid;
  for (int o = 0; o < m; ++o) order[o] = SlotOf(probes[o]);
  return valid;
}

// Step 2 of a pixel's blend: its selection from the `valid` probes into `s->chosen` (count in
// `s->chosen_count`); returns the selection's mass (the sum of its slot shares). `needed`: k + 1.
inline float ChooseSamples(const CompositeFrame& frame, const SurfacePixel& px, int valid,
                           float needed, const float* lut, TileScratch* s) {
  const BlendMode mode = frame.mode;
  const TileCandidates& tile = s->tile;
  Sample* chosen = s->chosen.data();
  int count = 0;
  // 2. Walk candidates by increasing penalty D, keep the visible ones whose
  // feather (frame edge, mask, silhouette) is not 0, until their slot shares
  // (SlotShare, fitness.h) add up to k+1: the k to blend and the threshold of
  // ULR's falloff, each photo counted by its feather. A masked photo counts for nothing and leaves its slot to the
  // next; one fading out at the edge of its support fades out of the count, so
  // the threshold, hence every weight, is continuous across every such edge.
  const int wanted = mode == BlendMode::kAverage ? frame.n : 1;  // the baselines
  float mass = 0.0f;
  for (int q = 0; q < valid; ++q) {
    if (mode != BlendMode::kViewDependent && count == wanted) break;
    const Probe pr = s->probes[q];
    const int t = SlotOf(pr);
    const int32_t j = tile.index[t];
    const Candidate& c = frame.candidates[j];
    const float u = tile.u[t], v = tile.v[t], z = tile.hz[t];
    const float d2 = tile.d2[t], n_dot_d = tile.n_dot_d[t];
    // Visible: the depth map's face, or (rarely) on that face's plane.
    if (!VisibleAlong(c, px.p, u, v, z, px.face, n_dot_d, d2)) continue;
    // Source pixels per output pixel: the surface patch one output pixel
    // covers, z_v / (f_v |cos_v|), seen by the source at f_r |cos_r| / z_r.
    glm::vec4 texel = SampleForFootprint(c, u, v, z, n_dot_d, d2, px.pixel_footprint, px.cos_v,
                                         px.cos_ratio_bound, lut);
    // The frame's own edge: the feather's outermost texels are not 0 (a photo
    // reproduces itself to its border), so it is ramped to 0 over the last half
    // pixel, where bilinear sampling clamps: continuous at the frame edge too.
    const float edge = std::min({u, c.width - u, v, c.height - v});
    if (edge < 0.5f) texel *= 2.0f * std::max(edge, 0.0f);
    if (!(texel.w > 0.0f)) continue;  // masked or outside: the next photo serves
    // A photo fading in or out of the frame's set (Candidate::presence) holds
    // that part of its slot.
    const float share = SlotShare(texel.w) * c.presence;
    chosen[count++] = {j, PenaltyOf(pr), texel, share};
    mass += share;
    if (mode == BlendMode::kViewDependent && mass >= needed) break;
  }
  s->chosen_count = count;
  return mass;
}

// Step 3 of a pixel's blend: the blend of its selection `chosen` (of that `mass`).
inline PixelBlend WeighSamples(const CompositeFrame& frame, const Sample* chosen, int count,
                               float mass, float needed) {
  const BlendMode mode = frame.mode;
  const std::vector<Candidate>& candidates = frame.candidates;
  // 3. Weights: ULR falloff x feather (or the baselines' flat weights), with the
  // threshold where the slot shares reach k+1 (SlotThreshold).
  float thresh = kInf;
  if (mode == BlendMode::kViewDependent && count > 0) {
    const Sample& last = chosen[count - 1];
    const float before = count >= 2 ? chosen[count - 2].penalty : 0.0f;
    thresh = UlrThreshold(chosen[0].penalty,
                          SlotThreshold(before, last.penalty, last.share, mass, needed));
  }
  PixelBlend blend;
  for (int o = 0; o < count; ++o) {
    const Sample& sample = chosen[o];
    float weight = sample.texel.w * candidates[sample.candidate].presence;
    if (mode == BlendMode::kViewDependent) {
      weight *= UlrWeight(sample.penalty, thresh, frame.options.epsilon);
    } else if (mode == BlendMode::kAverage) {
      weight = 1.0f;
    }
    if (!(weight > 0.0f)) continue;
    blend.Add(sample.texel, weight, candidates[sample.candidate].source,
              candidates[sample.candidate].correction);
  }
  return blend;
}

// The blend of pixel `i` into `out`, if the G-buffer covers it (the tile's candidates in
// `s->tile`).
inline void CompositePixel(const CompositeFrame& frame, size_t i, const float* lut,
                           TileScratch* s, RenderResult* out) {
  const GBuffer& g = frame.g;
  const int32_t face = g.face_id[i];
  if (face == kNoFace) return;
  SurfacePixel px;
  px.face = face;
  px.p = g.position[i];
  px.normal = g.normal[i];
  px.virtual_ray = glm::normalize(px.p - frame.virtual_center);
  px.cos_v = std::max(std::abs(glm::dot(px.normal, px.virtual_ray)), 1e-3f);
  px.pixel_footprint = g.depth[i] * frame.inv_focal;  // z_v / f_v
  px.cos_ratio_bound = CosRatioBound(px.cos_v);
  if (frame.interpolated != nullptr) {
    PixelBlend blend;
    if (frame.interpolated->Blend(frame.candidates, frame.mesh, face, px.p, px.normal, px.cos_v,
                                  px.pixel_footprint, lut, &blend)) {
      WritePixel(i, blend, out);
      return;
    }
  }
  const int32_t* rank_row = frame.mode == BlendMode::kBestPerFace
                                ? &frame.face_rank[static_cast<size_t>(face) * frame.n]
                                : nullptr;
  const int valid = ProbeCandidates(frame, px, rank_row, s);
  const float needed = static_cast<float>(frame.k + 1);
  const float mass = ChooseSamples(frame, px, valid, needed, lut, s);
  WritePixel(i, WeighSamples(frame, s->chosen.data(), s->chosen_count, mass, needed), out);
}

}  // namespace

void Composite(const std::vector<Candidate>& candidates, const LocalMesh& mesh,
               const GBuffer& g, const glm::vec3& virtual_center, float virtual_focal,
               const RenderOptions& options,
               const std::vector<int32_t>& face_rank, RenderResult* out,
               const InterpolatedWeights* interpolated) {
  const int w = g.width, h = g.height;
  out->SizeLayers(w, h);  // each tile clears its own pixels
  const int n = static_cast<int>(candidates.size());
  std::vector<Frustum> frusta;
  for (const Candidate& c : candidates) frusta.push_back(FrustumOf(c));
  const std::vector<uint8_t> same_side = SameSides(candidates, mesh, virtual_center);
  const CompositeFrame frame{candidates, mesh, g, virtual_center, options, face_rank,
                             interpolated, frusta, same_side, n, std::max(1, options.k),
                             options.blend, 1.0f / virtual_focal};

  const int tiles_x = (w + kTile - 1) / kTile, tiles_y = (h + kTile - 1) / kTile;
  tbb::parallel_for(
      tbb::blocked_range2d<int>(0, tiles_y, 1, 0, tiles_x, 4),
      [&, frame](const tbb::blocked_range2d<int>& range) {
        const float* lut = SrgbDecodeTable();
        TileScratch scratch(n);
        for (int ty = range.rows().begin(); ty != range.rows().end(); ++ty) {
          for (int tx = range.cols().begin(); tx != range.cols().end(); ++tx) {
            const int x0 = tx * kTile, y0 = ty * kTile;
            const int x1 = std::min(w, x0 + kTile), y1 = std::min(h, y0 + kTile);
            for (int y = y0; y < y1; ++y) out->ClearPixels(g.Index(x0, y), g.Index(x1, y));
            if (!CullTile(frame, x0, y0, x1, y1, &scratch)) continue;
            for (int y = y0; y < y1; ++y) {
              for (int x = x0; x < x1; ++x) CompositePixel(frame, g.Index(x, y), lut, &scratch, out);
            }
          }
        }
      });
}

}  // namespace vdtm
