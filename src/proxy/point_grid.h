// A uniform grid over points (cells sorted by key, looked up by binary search): neighbour
// queries for the noise estimate and local sampling for RANSAC, in O(points in nearby cells).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace vdtm {

class PointGrid {
 public:
  // `cell_size` > 0 in world units; capped below so that no axis has more than 2^20 cells.
  PointGrid(const std::vector<glm::dvec3>& points, double cell_size);

  // Indices of the k points nearest to `query` (itself included when it is one of the points),
  // nearest first; fewer when the points within 4 cells are fewer.
  void KNearest(const glm::dvec3& query, size_t k, std::vector<uint32_t>* out) const;
  // Indices of the points in the (2 r + 1)^3 cells around the cell of `query`.
  void InCells(const glm::dvec3& query, int r, std::vector<uint32_t>* out) const;

  double cell_size() const { return cell_size_; }

 private:
  uint64_t Key(int64_t x, int64_t y, int64_t z) const;
  glm::i64vec3 CellOf(const glm::dvec3& p) const;

  const std::vector<glm::dvec3>& points_;
  double cell_size_ = 1.0;
  glm::dvec3 origin_{0.0};
  std::vector<std::pair<uint64_t, uint32_t>> cells_;  // (cell key, point index), sorted
};

}  // namespace vdtm
