#include "proxy/point_grid.h"

#include <algorithm>
#include <cmath>

namespace vdtm {

namespace {
constexpr int64_t kCellsPerAxis = int64_t{1} << 20;
}

PointGrid::PointGrid(const std::vector<glm::dvec3>& points, double cell_size) : points_(points) {
  glm::dvec3 lo(0.0), hi(0.0);
  if (!points.empty()) lo = hi = points[0];
  for (const glm::dvec3& p : points) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  const glm::dvec3 span = hi - lo;
  const double largest = std::max({span.x, span.y, span.z});
  cell_size_ = std::max(cell_size, largest / static_cast<double>(kCellsPerAxis - 2));
  if (!(cell_size_ > 0.0)) cell_size_ = 1.0;
  origin_ = lo;
  std::vector<std::pair<uint64_t, uint32_t>> cells;
  cells.reserve(points.size());
  for (uint32_t i = 0; i < points.size(); ++i) {
    const glm::i64vec3 c = CellOf(points[i]);
    cells.emplace_back(Key(c.x, c.y, c.z), i);
  }
  std::sort(cells.begin(), cells.end());
  order_.resize(cells.size());
  for (size_t k = 0; k < cells.size(); ++k) {
    order_[k] = cells[k].second;
    auto [it, inserted] = ranges_.try_emplace(cells[k].first, static_cast<uint32_t>(k), static_cast<uint32_t>(k + 1));
    if (!inserted) it->second.second = static_cast<uint32_t>(k + 1);
  }
}

glm::i64vec3 PointGrid::CellOf(const glm::dvec3& p) const {
  const glm::dvec3 f = glm::floor((p - origin_) / cell_size_);
  return glm::i64vec3(f);
}

uint64_t PointGrid::Key(int64_t x, int64_t y, int64_t z) const {
  // Out-of-range cells map to an empty key (no point lies outside [0, kCellsPerAxis)).
  if (x < 0 || y < 0 || z < 0 || x >= kCellsPerAxis || y >= kCellsPerAxis || z >= kCellsPerAxis)
    return ~uint64_t{0};
  return (static_cast<uint64_t>(x) << 40) | (static_cast<uint64_t>(y) << 20) | static_cast<uint64_t>(z);
}

void PointGrid::InCells(const glm::dvec3& query, int r, std::vector<uint32_t>* out) const {
  out->clear();
  const glm::i64vec3 c = CellOf(query);
  for (int64_t dx = -r; dx <= r; ++dx) {
    for (int64_t dy = -r; dy <= r; ++dy) {
      for (int64_t dz = -r; dz <= r; ++dz) {
        const uint64_t key = Key(c.x + dx, c.y + dy, c.z + dz);
        if (key == ~uint64_t{0}) continue;
        const auto it = ranges_.find(key);
        if (it == ranges_.end()) continue;
        out->insert(out->end(), order_.begin() + it->second.first, order_.begin() + it->second.second);
      }
    }
  }
}

void PointGrid::KNearest(const glm::dvec3& query, size_t k, std::vector<uint32_t>* out, int max_ring) const {
  // Reused per thread: this runs once per point.
  thread_local std::vector<uint32_t> candidates;
  thread_local std::vector<std::pair<double, uint32_t>> by_distance;
  for (int r = 1; r <= max_ring; ++r) {
    InCells(query, r, &candidates);
    by_distance.clear();
    for (uint32_t i : candidates) by_distance.emplace_back(glm::length(points_[i] - query), i);
    const size_t n = std::min(k, by_distance.size());
    std::partial_sort(by_distance.begin(), by_distance.begin() + n, by_distance.end());
    // Every point within r cells of the query's cell has been seen, so the k nearest are exact
    // once the k-th lies within r cell sizes.
    if (n == k && by_distance[n - 1].first <= r * cell_size_) break;
  }
  out->clear();
  const size_t n = std::min(k, by_distance.size());
  for (size_t i = 0; i < n; ++i) out->push_back(by_distance[i].second);
}

}  // namespace vdtm
