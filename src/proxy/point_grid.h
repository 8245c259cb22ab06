// A uniform grid over points (points grouped by cell, cells found by hashing): neighbour
// queries for the noise estimate and local sampling for RANSAC, in O(points in nearby cells).
#pragma once

#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace vdtm {

class PointGrid {
 public:
  // `cell_size` > 0 in world units; capped below so that no axis has more than 2^20 cells.
  PointGrid(const std::vector<glm::dvec3>& points, double cell_size);

  // Indices of the k points nearest to `query` (itself included when it is one of the points),
  // nearest first; fewer when the points within `max_ring` cells are fewer. Exact when the k-th
  // lies within max_ring cell sizes; otherwise the k nearest of those cells.
  void KNearest(const glm::dvec3& query, size_t k, std::vector<uint32_t>* out, int max_ring = 4) const;
  // Indices of the points in the (2 r + 1)^3 cells around the cell of `query`.
  void InCells(const glm::dvec3& query, int r, std::vector<uint32_t>* out) const;

  double cell_size() const { return cell_size_; }

 private:
  uint64_t Key(int64_t x, int64_t y, int64_t z) const;
  glm::i64vec3 CellOf(const glm::dvec3& p) const;

  const std::vector<glm::dvec3>& points_;
  double cell_size_ = 1.0;
  glm::dvec3 origin_{0.0};
  std::vector<uint32_t> order_;  // point indices grouped by cell
  std::unordered_map<uint64_t, std::pair<uint32_t, uint32_t>> ranges_;  // cell key -> [begin, end) in order_
};

}  // namespace vdtm
