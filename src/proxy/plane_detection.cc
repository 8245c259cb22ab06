#include "proxy/plane_detection.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <unordered_map>

#include "core/error.h"
#include "core/numbers.h"
#include "proxy/point_grid.h"

namespace vdtm {
namespace {

// SplitMix64 (Steele, Lea, Flood 2014): the same sequence on every standard library.
class Random {
 public:
  explicit Random(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  size_t Below(size_t n) { return static_cast<size_t>(Next() % n); }

 private:
  uint64_t state_;
};

bool NormalAgrees(const PlaneDetectionOptions& options, uint32_t i, const glm::dvec3& normal) {
  if (options.normals == nullptr) return true;
  const glm::dvec3& n = (*options.normals)[i];
  if (n == glm::dvec3(0.0)) return true;
  // Cached: this runs for every point of every hypothesis.
  thread_local double cached_angle = -1.0, cached_cos = 0.0;
  if (options.max_normal_angle_deg != cached_angle) {
    cached_angle = options.max_normal_angle_deg;
    cached_cos = std::cos(cached_angle * kPi / 180.0);
  }
  return std::abs(glm::dot(n, normal)) >= cached_cos;
}

}  // namespace

std::vector<uint32_t> RefinePlane(const std::vector<glm::dvec3>& positions,
                                  const std::vector<double>& weights,
                                  const std::vector<uint32_t>& candidates,
                                  const PlaneDetectionOptions& options, int rounds, Plane* plane,
                                  double* support, double* rms) {
  const double threshold = options.threshold;
  std::vector<uint32_t> inliers;
  std::vector<glm::dvec3> points;
  std::vector<double> point_weights;
  for (int round = 0; round <= rounds; ++round) {
    inliers.clear();
    double total = 0.0;
    for (uint32_t i : candidates) {
      if (std::abs(plane->SignedDistance(positions[i])) < threshold && NormalAgrees(options, i, plane->normal)) {
        inliers.push_back(i);
        total += weights[i];
      }
    }
    *support = total;
    if (round == rounds || inliers.size() < 3 || total <= 0.0) break;
    points.clear();
    point_weights.clear();
    for (uint32_t i : inliers) {
      points.push_back(positions[i]);
      point_weights.push_back(weights[i]);
    }
    const Plane refit = FitPlaneLeastSquares(points, point_weights, rms);
    // Keep the hypothesis' orientation so callers can rely on a stable sign.
    *plane = glm::dot(refit.normal, plane->normal) < 0.0 ? Plane{-refit.normal, -refit.offset} : refit;
  }
  return inliers;
}

std::vector<uint32_t> LargestConnectedPatch(const std::vector<glm::dvec3>& positions,
                                            const std::vector<double>& weights,
                                            const std::vector<uint32_t>& inliers, const Plane& plane,
                                            double cell) {
  if (inliers.empty() || !(cell > 0.0)) return inliers;
  const glm::dvec3 n = plane.normal;
  const glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(n, helper)), v = glm::cross(n, u);
  auto key = [](int64_t a, int64_t b) { return (static_cast<uint64_t>(a) << 32) ^ static_cast<uint64_t>(b & 0xffffffff); };
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells;  // cell -> positions in `inliers`
  std::vector<std::pair<int64_t, int64_t>> cell_of(inliers.size());
  for (uint32_t k = 0; k < inliers.size(); ++k) {
    const glm::dvec3& p = positions[inliers[k]];
    const int64_t a = static_cast<int64_t>(std::floor(glm::dot(p, u) / cell));
    const int64_t b = static_cast<int64_t>(std::floor(glm::dot(p, v) / cell));
    cell_of[k] = {a, b};
    cells[key(a, b)].push_back(k);
  }
  std::unordered_map<uint64_t, int> label;
  std::vector<double> component_weight;
  std::vector<std::pair<int64_t, int64_t>> stack;
  for (uint32_t k = 0; k < inliers.size(); ++k) {
    if (label.count(key(cell_of[k].first, cell_of[k].second))) continue;
    const int id = static_cast<int>(component_weight.size());
    component_weight.push_back(0.0);
    stack.push_back(cell_of[k]);
    label[key(cell_of[k].first, cell_of[k].second)] = id;
    while (!stack.empty()) {
      const auto [a, b] = stack.back();
      stack.pop_back();
      for (uint32_t m : cells[key(a, b)]) component_weight[id] += weights[inliers[m]];
      for (int64_t da = -1; da <= 1; ++da) {
        for (int64_t db = -1; db <= 1; ++db) {
          const uint64_t neighbour = key(a + da, b + db);
          if (!cells.count(neighbour) || label.count(neighbour)) continue;
          label[neighbour] = id;
          stack.push_back({a + da, b + db});
        }
      }
    }
  }
  const int best = static_cast<int>(std::max_element(component_weight.begin(), component_weight.end()) -
                                    component_weight.begin());
  std::vector<uint32_t> patch;
  for (uint32_t k = 0; k < inliers.size(); ++k)
    if (label[key(cell_of[k].first, cell_of[k].second)] == best) patch.push_back(inliers[k]);
  return patch;
}

namespace {

constexpr size_t kScoreSample = 3000;
constexpr int kFinalists = 3;

// The detection's input, as every step reads it.
struct PlaneInput {
  const std::vector<glm::dvec3>& positions;
  const std::vector<double>& weights;
  const PlaneDetectionOptions& options;
};

struct Hypothesis {
  Plane plane;
  double score = -1.0;
};

// The plane through a remaining point and two unassigned ones of its neighbourhood (unscored),
// unless the draw gives no usable triple.
std::optional<Hypothesis> DrawHypothesis(const PlaneInput& in, const PointGrid& grid,
                                         const std::vector<bool>& assigned,
                                         const std::vector<uint32_t>& remaining, Random& random,
                                         std::vector<uint32_t>* neighbours,
                                         std::vector<uint32_t>* local) {
  const std::vector<glm::dvec3>& positions = in.positions;
  const PlaneDetectionOptions& options = in.options;
  const uint32_t i0 = remaining[random.Below(remaining.size())];
  grid.InCells(positions[i0], 1, neighbours);
  local->clear();
  for (uint32_t n : *neighbours)
    if (!assigned[n] && n != i0 && in.weights[n] > 0.0) local->push_back(n);
  if (local->size() < 2) return std::nullopt;
  const uint32_t i1 = (*local)[random.Below(local->size())];
  const uint32_t i2 = (*local)[random.Below(local->size())];
  if (i1 == i2) return std::nullopt;
  const glm::dvec3 e1 = positions[i1] - positions[i0], e2 = positions[i2] - positions[i0];
  const glm::dvec3 cross = glm::cross(e1, e2);
  const double cross_length = glm::length(cross);
  // Nearly collinear triples give arbitrary normals.
  if (cross_length <= 0.1 * glm::length(e1) * glm::length(e2)) return std::nullopt;
  Hypothesis h;
  h.plane.normal = cross / cross_length;
  h.plane.offset = glm::dot(h.plane.normal, positions[i0]);
  if (!NormalAgrees(options, i0, h.plane.normal) || !NormalAgrees(options, i1, h.plane.normal) ||
      !NormalAgrees(options, i2, h.plane.normal))
    return std::nullopt;
  return h;
}

// The kFinalists best of options.iterations hypotheses, best first, scored on `sample`
// (score -1: none).
std::vector<Hypothesis> BestHypotheses(const PlaneInput& in, const PointGrid& grid,
                                       const std::vector<bool>& assigned,
                                       const std::vector<uint32_t>& remaining,
                                       const std::vector<uint32_t>& sample, Random& random,
                                       std::vector<uint32_t>* neighbours,
                                       std::vector<uint32_t>* local) {
  const PlaneDetectionOptions& options = in.options;
  std::vector<Hypothesis> best(kFinalists);
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    std::optional<Hypothesis> drawn =
        DrawHypothesis(in, grid, assigned, remaining, random, neighbours, local);
    if (!drawn) continue;
    Hypothesis& h = *drawn;
    h.score = 0.0;
    for (uint32_t i : sample)
      if (std::abs(h.plane.SignedDistance(in.positions[i])) < options.threshold &&
          NormalAgrees(options, i, h.plane.normal))
        h.score += in.weights[i];
    if (h.score > best.back().score) {
      best.back() = h;
      std::sort(best.begin(), best.end(), [](const Hypothesis& a, const Hypothesis& b) { return a.score > b.score; });
    }
  }
  return best;
}

// The finalist with the most support once refined on all remaining points (support -1: none).
DetectedPlane RefineFinalists(const PlaneInput& in, const std::vector<Hypothesis>& best,
                              const std::vector<uint32_t>& remaining) {
  const std::vector<glm::dvec3>& positions = in.positions;
  const std::vector<double>& weights = in.weights;
  const PlaneDetectionOptions& options = in.options;
  DetectedPlane winner;
  winner.support = -1.0;
  for (const Hypothesis& h : best) {
    if (h.score < 0.0) continue;
    DetectedPlane candidate;
    candidate.plane = h.plane;
    candidate.inliers = RefinePlane(positions, weights, remaining, options, 3,
                                    &candidate.plane, &candidate.support, &candidate.rms);
    if (options.connectivity_cell > 0.0 && candidate.inliers.size() >= 3) {
      const std::vector<uint32_t> patch = LargestConnectedPatch(
          positions, weights, candidate.inliers, candidate.plane, options.connectivity_cell);
      if (patch.size() >= 3) {
        candidate.inliers = RefinePlane(positions, weights, patch, options, 1, &candidate.plane,
                                        &candidate.support, &candidate.rms);
      }
    }
    if (candidate.support > winner.support) winner = std::move(candidate);
  }
  return winner;
}

// Sequential RANSAC lets an early plane keep every point within the threshold, e.g. a strip of
// ground along the foot of a wall, which tilts the wall. Give each point to its nearest plane
// and refit, twice.
void ReassignToNearest(const PlaneInput& in, std::vector<DetectedPlane>* planes_out) {
  const std::vector<glm::dvec3>& positions = in.positions;
  const std::vector<double>& weights = in.weights;
  const PlaneDetectionOptions& options = in.options;
  std::vector<DetectedPlane>& planes = *planes_out;
  for (int round = 0; round < 2 && planes.size() > 1; ++round) {
    std::vector<std::vector<uint32_t>> members(planes.size());
    for (uint32_t i = 0; i < positions.size(); ++i) {
      if (weights[i] <= 0.0) continue;
      int nearest = -1;
      double nearest_distance = options.threshold;
      for (size_t j = 0; j < planes.size(); ++j) {
        const double d = std::abs(planes[j].plane.SignedDistance(positions[i]));
        if (d < nearest_distance && NormalAgrees(options, i, planes[j].plane.normal))
          nearest_distance = d, nearest = static_cast<int>(j);
      }
      if (nearest >= 0) members[nearest].push_back(i);
    }
    for (size_t j = 0; j < planes.size(); ++j) {
      if (members[j].size() < 3) continue;
      DetectedPlane& plane = planes[j];
      plane.inliers = RefinePlane(positions, weights, members[j], options, 1, &plane.plane,
                                  &plane.support, &plane.rms);
      if (options.connectivity_cell > 0.0 && plane.inliers.size() >= 3) {
        plane.inliers = LargestConnectedPatch(positions, weights, plane.inliers, plane.plane,
                                              options.connectivity_cell);
        plane.support = 0.0;
        for (uint32_t i : plane.inliers) plane.support += weights[i];
      }
    }
  }
}

}  // namespace

std::vector<DetectedPlane> DetectPlanes(const std::vector<glm::dvec3>& positions,
                                        const std::vector<double>& weights,
                                        const PlaneDetectionOptions& options) {
  VDTM_CHECK(positions.size() == weights.size());
  VDTM_CHECK_MSG(options.threshold > 0.0, "plane detection needs a positive threshold");
  const PlaneInput in{positions, weights, options};
  const double locality = options.locality > 0.0 ? options.locality : 20.0 * options.threshold;
  const PointGrid grid(positions, locality);
  Random random(options.seed);
  std::vector<bool> assigned(positions.size(), false);
  std::vector<DetectedPlane> planes;
  std::vector<uint32_t> remaining, sample, neighbours, local;

  while (static_cast<int>(planes.size()) < options.max_planes) {
    remaining.clear();
    for (uint32_t i = 0; i < positions.size(); ++i)
      if (!assigned[i] && weights[i] > 0.0) remaining.push_back(i);
    if (remaining.size() < 3) break;
    // Hypotheses are scored on a random subset; the finalists on all remaining points.
    sample.clear();
    if (remaining.size() <= kScoreSample) {
      sample = remaining;
    } else {
      for (size_t s = 0; s < kScoreSample; ++s) sample.push_back(remaining[random.Below(remaining.size())]);
    }
    const std::vector<Hypothesis> best =
        BestHypotheses(in, grid, assigned, remaining, sample, random, &neighbours, &local);
    DetectedPlane winner = RefineFinalists(in, best, remaining);
    if (winner.support < options.min_support || winner.inliers.size() < 3) break;
    for (uint32_t i : winner.inliers) assigned[i] = true;
    planes.push_back(std::move(winner));
  }
  ReassignToNearest(in, &planes);
  std::erase_if(planes, [&](const DetectedPlane& p) { return p.inliers.size() < 3 || p.support < options.min_support; });
  std::stable_sort(planes.begin(), planes.end(),
                   [](const DetectedPlane& a, const DetectedPlane& b) { return a.support > b.support; });
  return planes;
}

}  // namespace vdtm
