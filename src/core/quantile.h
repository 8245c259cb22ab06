// The q-quantile of a sample (the element of rank floor(q (n - 1)), no interpolation); 0 for an
// empty sample. Takes its argument by value: nth_element reorders it.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace vdtm {

inline double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  const size_t i = static_cast<size_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(i), values.end());
  return values[i];
}

}  // namespace vdtm
