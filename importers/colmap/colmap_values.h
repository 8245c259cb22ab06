// Checks shared by the text and binary COLMAP readers (internal to importers/colmap).
#pragma once

#include <algorithm>
#include <cmath>
#include <string_view>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>
#include <string>
#include <unordered_set>

#include "core/error.h"
#include "geometry/camera.h"
#include "geometry/rigid3.h"

namespace vdtm::colmap_detail {

// Throws "<what> is not a finite number (<value>)". Inline fast path: readers call it for every
// number of a million-point file.
[[noreturn]] void FailNotFinite(double value, const InputLocation& where, std::string_view what);
inline void CheckFinite(double value, const InputLocation& where, std::string_view what) {
  if (!std::isfinite(value)) FailNotFinite(value, where, what);
}

// Quaternion (qw, qx, qy, qz) as stored by COLMAP, normalised; a zero or non-finite one throws.
glm::dquat CheckedQuaternion(double qw, double qx, double qy, double qz,
                             const InputLocation& where);

// Model id and parameter count of a camera; width/height positive; parameters finite.
// Throws "unsupported camera model id N (COLMAP 3.8 defines 0..10)" for newer models.
CameraModelId CheckedModelId(int64_t model_id, const InputLocation& where);
void CheckCamera(const Camera& camera, const InputLocation& where);

// Throws "duplicate <what> id N" when `id` was already seen.
template <typename Id>
void CheckUnique(std::unordered_set<Id>& seen, Id id, const InputLocation& where,
                 const char* what) {
  if (!seen.insert(id).second) {
    throw InputError(where, std::string("duplicate ") + what + " id " + std::to_string(id));
  }
}

// For large tables (a million points) a hash set per entry is slow: collect (id, position) pairs
// and sort once. Returns the repeat that comes first in the file, as (id, its position).
template <typename Id>
std::optional<std::pair<Id, int64_t>> FirstDuplicate(std::vector<std::pair<Id, int64_t>> ids) {
  std::sort(ids.begin(), ids.end());
  std::optional<std::pair<Id, int64_t>> first;
  for (size_t i = 1; i < ids.size(); ++i) {
    if (ids[i].first == ids[i - 1].first && (!first || ids[i].second < first->second)) first = ids[i];
  }
  return first;
}

// Image names are relative paths inside the images folder.
void CheckImageName(const std::string& name, const InputLocation& where);

}  // namespace vdtm::colmap_detail
